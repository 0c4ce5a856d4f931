target_sources(confmap PRIVATE features.cc confidence.cc sgbm_matcher.cc depth.cc stereo.cc pfm.cc calibration.cc
               rectifier.cc)
# The confidence's channel loops are float reductions; -fopenmp-simd lets the compiler vectorise
# them (no OpenMP runtime is linked). The library target lives one directory up.
if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.18)
  set_source_files_properties(confidence.cc TARGET_DIRECTORY confmap PROPERTIES COMPILE_OPTIONS -fopenmp-simd)
endif()
confmap_add_test(stereo_test features_test.cc confidence_test.cc depth_test.cc calibration_test.cc rectifier_test.cc
                 sgbm_matcher_test.cc pfm_test.cc stereo_options_test.cc)
add_subdirectory(raft)
