confmap_add_stage(jobs SOURCES dataset_run.cc demo.cc explore.cc frame_sources.cc map_tools.cc stereo_evaluation.cc stereo_pair.cc view_outputs.cc
                  DEPENDS core map tsdf mesh esdf plan stereo io eval viz sim pipeline)
confmap_add_test(jobs_test mapper_test.cc dataset_run_test.cc map_tools_test.cc stereo_evaluation_test.cc)
confmap_add_test(explore_test LABEL e2e explore_test.cc)  # closed-loop dives: rendering and mapping, seconds each
confmap_add_fuzz(run_options_fuzz run_options_fuzz.cc)
