target_sources(confmap PRIVATE atomic_file.cc euroc.cc ply.cc tum.cc)
target_sources(confmap PRIVATE npy.cc)
confmap_add_test(io_test ply_test.cc tum_test.cc npy_test.cc)
