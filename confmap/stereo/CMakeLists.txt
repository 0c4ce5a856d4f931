confmap_add_stage(stereo SOURCES features.cc confidence.cc census_sgm.cc sgbm_matcher.cc depth.cc stereo.cc pfm.cc calibration.cc
                  rectifier.cc stereo_rig.cc DEPENDS core)
# The confidence's channel loops are float reductions; -fopenmp-simd lets the compiler vectorise
# them (no OpenMP runtime is linked). Without errno, square roots of the features' norms vectorise.
set_source_files_properties(confidence.cc PROPERTIES COMPILE_OPTIONS "-fopenmp-simd;-fno-math-errno")
set_source_files_properties(features.cc PROPERTIES COMPILE_OPTIONS -fno-math-errno)
confmap_add_test(stereo_test features_test.cc confidence_test.cc depth_test.cc calibration_test.cc rectifier_test.cc
                 sgbm_matcher_test.cc pfm_test.cc stereo_options_test.cc stereo_rig_test.cc)
add_subdirectory(raft)
confmap_add_fuzz(calibration_fuzz calibration_fuzz.cc)
confmap_add_fuzz(pfm_fuzz pfm_fuzz.cc)
