target_sources(confmap PRIVATE sparsification.cc stereo_metrics.cc)
confmap_add_test(eval_test sparsification_test.cc stereo_metrics_test.cc)
