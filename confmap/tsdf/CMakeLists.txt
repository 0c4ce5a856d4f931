confmap_add_stage(tsdf SOURCES weighting.cc tsdf_integrator.cc internal/frame_geometry.cc internal/projective_integrator.cc
                  internal/raycast_integrator.cc
                  DEPENDS core map)
confmap_add_test(tsdf_test weighting_test.cc tsdf_integrator_test.cc internal/local_depth_test.cc)
