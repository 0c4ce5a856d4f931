target_sources(confmap PRIVATE atomic_file.cc ply.cc)
confmap_add_test(io_test ply_test.cc)
