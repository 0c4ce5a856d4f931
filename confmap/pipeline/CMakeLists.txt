target_sources(confmap PRIVATE dataset_run.cc depth_fusion.cc mapper.cc)
