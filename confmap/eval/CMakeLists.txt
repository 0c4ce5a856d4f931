confmap_add_stage(eval SOURCES mesh_metrics.cc sparsification.cc stereo_metrics.cc DEPENDS core stereo)
confmap_add_test(eval_test mesh_metrics_test.cc sparsification_test.cc stereo_metrics_test.cc aloe_pair_test.cc)
