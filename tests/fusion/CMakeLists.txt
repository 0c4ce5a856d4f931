# Fusion across stages: depth with simulated noise (sim/) into the TSDF (tsdf/), judged by the
# mesh (mesh/) against analytic surfaces.
confmap_add_test(fusion_test LABEL e2e noisy_depth_test.cc)
