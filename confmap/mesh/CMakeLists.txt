target_sources(confmap PRIVATE marching_cubes.cc)
confmap_add_test(mesh_test marching_cubes_test.cc)
