confmap_add_stage(mesh SOURCES marching_cubes.cc voxel_confidence.cc DEPENDS core map tsdf)
confmap_add_test(mesh_test marching_cubes_test.cc voxel_confidence_test.cc)
