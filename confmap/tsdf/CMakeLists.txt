target_sources(confmap PRIVATE weighting.cc tsdf_integrator.cc projective_integrator.cc raycast_integrator.cc)
confmap_add_test(tsdf_test weighting_test.cc tsdf_integrator_test.cc)
