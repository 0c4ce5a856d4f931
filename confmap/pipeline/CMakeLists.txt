target_sources(confmap PRIVATE dataset_run.cc demo.cc depth_fusion.cc mapper.cc stereo_evaluation.cc)
confmap_add_test(pipeline_test mapper_test.cc dataset_run_test.cc stereo_evaluation_test.cc)
