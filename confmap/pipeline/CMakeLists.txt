target_sources(confmap PRIVATE dataset_run.cc demo.cc depth_fusion.cc mapper.cc)
