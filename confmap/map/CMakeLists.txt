target_sources(confmap PRIVATE layer.cc)
confmap_add_test(map_test index_test.cc layer_test.cc)
