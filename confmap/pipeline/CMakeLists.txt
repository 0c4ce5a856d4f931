target_sources(confmap PRIVATE depth_fusion.cc)
