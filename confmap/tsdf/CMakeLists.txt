confmap_add_stage(tsdf SOURCES weighting.cc tsdf_integrator.cc projective_integrator.cc raycast_integrator.cc
                  DEPENDS core map)
confmap_add_test(tsdf_test weighting_test.cc tsdf_integrator_test.cc)
