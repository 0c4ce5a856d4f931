confmap_add_stage(io SOURCES euroc.cc ply.cc tum.cc DEPENDS core stereo)
confmap_add_test(io_test ply_test.cc tum_test.cc euroc_test.cc)
