target_sources(confmap PRIVATE atomic_file.cc euroc.cc ply.cc tum.cc)
confmap_add_test(io_test ply_test.cc tum_test.cc)
