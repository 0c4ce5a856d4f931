confmap_add_stage(pipeline SOURCES depth_input.cc map_memory.cc mapper.cc presets.cc DEPENDS core map tsdf mesh esdf stereo io)
confmap_add_test(pipeline_test depth_input_test.cc mapper_depth_test.cc map_memory_test.cc mapper_eviction_test.cc presets_test.cc)
