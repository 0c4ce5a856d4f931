confmap_add_stage(pipeline SOURCES dataset_run.cc demo.cc depth_fusion.cc map_memory.cc map_tools.cc mapper.cc stereo_evaluation.cc DEPENDS core map tsdf mesh esdf stereo io eval viz sim)
confmap_add_test(pipeline_test mapper_test.cc mapper_depth_test.cc map_memory_test.cc mapper_eviction_test.cc dataset_run_test.cc map_tools_test.cc stereo_evaluation_test.cc)
confmap_add_fuzz(run_options_fuzz run_options_fuzz.cc)
