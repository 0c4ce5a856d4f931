target_sources(confmap PRIVATE mesh_metrics.cc sparsification.cc stereo_metrics.cc)
confmap_add_test(eval_test mesh_metrics_test.cc sparsification_test.cc stereo_metrics_test.cc)
