# Shared fixtures for every test: analytic scenes rendered to depth, small helpers.
file(GLOB CONFMAP_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(confmap_test_support STATIC ${CONFMAP_TEST_SUPPORT_SOURCES})
target_link_libraries(confmap_test_support PUBLIC confmap GTest::gtest)
target_compile_definitions(confmap_test_support PUBLIC
  CONFMAP_OPENCV_SAMPLES_DIR="${CONFMAP_OPENCV_SAMPLES_DIR}"
  CONFMAP_REAL_DATA_DIR="${CONFMAP_REAL_DATA_DIR}")

# What the readers' fuzz targets share (the targets sit beside their readers as *_fuzz.cc).
add_library(confmap_fuzz_support STATIC fuzz/fuzz.cc)
target_link_libraries(confmap_fuzz_support PUBLIC confmap)

# Tests that cross stages.
add_subdirectory(fusion)

# End-to-end tests of the command-line tool.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  add_subdirectory(cli)
endif()
