confmap_add_stage(jobs SOURCES dataset_run.cc demo.cc depth_fusion.cc map_tools.cc stereo_evaluation.cc view_outputs.cc
                  DEPENDS core map tsdf mesh esdf stereo io eval viz sim pipeline)
confmap_add_test(jobs_test mapper_test.cc dataset_run_test.cc map_tools_test.cc stereo_evaluation_test.cc)
confmap_add_fuzz(run_options_fuzz run_options_fuzz.cc)
