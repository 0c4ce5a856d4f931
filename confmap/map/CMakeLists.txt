confmap_add_stage(map SOURCES layer.cc DEPENDS core)
confmap_add_test(map_test index_test.cc layer_test.cc)
