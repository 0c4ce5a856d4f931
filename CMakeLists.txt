cmake_minimum_required(VERSION 3.16)
project(confmap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(CONFMAP_BUILD_TESTS "Build the unit tests" ON)
option(CONFMAP_BUILD_BENCH "Build the benchmarks" ON)
set(CONFMAP_OPENCV_SAMPLES_DIR /usr/share/doc/opencv-doc/examples/data CACHE PATH
    "OpenCV sample data (Debian opencv-doc): Middlebury Aloe pair, chessboard stereo set")
option(CONFMAP_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(CONFMAP_TSAN "Build with the thread sanitizer (the threaded integrators' race check)" OFF)
option(CONFMAP_FUZZ "Link the readers' fuzz targets with libFuzzer (clang; implies CONFMAP_SANITIZE)" OFF)
set(CONFMAP_FUZZ_SECONDS 30 CACHE STRING "Seconds each fuzz target runs under CTest when CONFMAP_FUZZ is on")

if(CONFMAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CONFMAP_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(CONFMAP_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(CONFMAP_TSAN)
  if(CONFMAP_SANITIZE)
    message(FATAL_ERROR "CONFMAP_TSAN cannot be combined with CONFMAP_SANITIZE or CONFMAP_FUZZ (ASan)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(CONFMAP_SANITIZE)
  # Findings stop the test that hit them. clang also checks float-to-int casts that overflow
  # (a NaN or 1e12 read from a file and cast to a size), which gcc's UBSan cannot.
  set(confmap_sanitizers address,undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(confmap_sanitizers address,undefined,float-cast-overflow)
  endif()
  add_compile_options(-fsanitize=${confmap_sanitizers} -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${confmap_sanitizers})
endif()
add_compile_options(-Wall -Wextra)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d flann)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)

# libtorch (Debian libtorch-dev) for the RAFT-Stereo matcher; optional: without it the rest builds
# and `--matcher raft` says the build lacks it. Only confmap/stereo/raft/ sees its headers.
if(NOT DEFINED CONFMAP_WITH_TORCH OR CONFMAP_WITH_TORCH)
  find_package(Torch QUIET)
endif()
option(CONFMAP_WITH_TORCH "Build the RAFT-Stereo matcher on libtorch" ${Torch_FOUND})
if(CONFMAP_WITH_TORCH AND NOT Torch_FOUND)
  message(FATAL_ERROR "CONFMAP_WITH_TORCH is ON but libtorch was not found (install libtorch-dev)")
endif()
# ROS 1 from Debian's packages (libroscpp-dev, librosbag-storage-dev, libcv-bridge-dev, libtf2-dev and
# the message packages) for `run --bag`, `simulate --format rosbag` and the live node; optional:
# without it the rest builds and those options say the build lacks them. Only ros/ sees ROS headers.
if(NOT DEFINED CONFMAP_WITH_ROS OR CONFMAP_WITH_ROS)
  find_path(CONFMAP_ROSBAG_INCLUDE_DIR rosbag/bag.h)
  find_library(CONFMAP_ROSBAG_LIBRARY rosbag_storage)
  find_library(CONFMAP_ROSCPP_LIBRARY roscpp)
  find_library(CONFMAP_CV_BRIDGE_LIBRARY cv_bridge)
  find_library(CONFMAP_TF2_LIBRARY tf2)
endif()
if(CONFMAP_ROSBAG_INCLUDE_DIR AND CONFMAP_ROSBAG_LIBRARY AND CONFMAP_ROSCPP_LIBRARY AND CONFMAP_CV_BRIDGE_LIBRARY AND CONFMAP_TF2_LIBRARY)
  set(confmap_ros_found ON)
else()
  set(confmap_ros_found OFF)
endif()
option(CONFMAP_WITH_ROS "Build ROS 1 support: bags in run and simulate, the confmap_node" ${confmap_ros_found})
if(CONFMAP_WITH_ROS AND NOT confmap_ros_found)
  message(FATAL_ERROR "CONFMAP_WITH_ROS is ON but ROS 1 was not found (run scripts/install-deps.sh)")
endif()
# Python bindings (python/, Debian pybind11-dev): on when pybind11 is found. The stage libraries
# are then built position-independent so the extension module can link them.
if(NOT DEFINED CONFMAP_WITH_PYTHON OR CONFMAP_WITH_PYTHON)
  include(cmake/python.cmake)
endif()
option(CONFMAP_WITH_PYTHON "Build the Python module (pybind11)" ${pybind11_FOUND})
if(CONFMAP_WITH_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "CONFMAP_WITH_PYTHON is ON but pybind11 was not found (install pybind11-dev python3-dev)")
endif()
if(CONFMAP_WITH_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
set(CONFMAP_REAL_DATA_DIR ${PROJECT_SOURCE_DIR}/../shared/real CACHE PATH
    "Real recordings (EuRoC frames, stereo pairs with ground truth, Kalibr files); tests on them skip when absent")
set(CONFMAP_RAFT_REFERENCE_DIR ${PROJECT_SOURCE_DIR}/../shared/raft_stereo CACHE PATH
    "RAFT-Stereo reference outputs (checkpoint, pair, official outputs) for the RAFT tests")

if(CONFMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# confmap_add_test(NAME [LABEL label] src...): one GoogleTest executable, its tests registered with
# CTest under LABEL (unit by default; e2e, ros), except those with "Real" in their names, which read
# ../shared and are labelled real (tests/support/real_data.h enforces the naming).
function(confmap_add_test name)
  if(CONFMAP_BUILD_TESTS)
    cmake_parse_arguments(T "" "LABEL" "" ${ARGN})
    if(NOT T_LABEL)
      set(T_LABEL unit)
    endif()
    add_executable(${name} ${T_UNPARSED_ARGUMENTS})
    target_link_libraries(${name} PRIVATE confmap confmap_test_support GTest::gtest_main)
    gtest_discover_tests(${name} TEST_FILTER "-*Real*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${T_LABEL})
    gtest_discover_tests(${name} TEST_FILTER "*Real*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS real)
  endif()
endfunction()

# confmap_add_fuzz(NAME src...): a reader's fuzz target (tests/fuzz/fuzz.h). With CONFMAP_FUZZ it
# links libFuzzer and CTest fuzzes it for CONFMAP_FUZZ_SECONDS from its seed corpus; otherwise CTest
# replays the corpus tests/fuzz/corpus/NAME/ through it.
function(confmap_add_fuzz name)
  if(NOT CONFMAP_BUILD_TESTS)
    return()
  endif()
  set(corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${name})
  if(CONFMAP_FUZZ)
    add_executable(${name} ${ARGN})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    # New inputs go to a scratch folder; the seed corpus in the source tree stays as committed.
    add_test(NAME Fuzz.${name}
             COMMAND sh -c "mkdir -p found && exec \"$0\" -max_total_time=${CONFMAP_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 found \"$1\""
                     $<TARGET_FILE:${name}> ${corpus}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Fuzz.${name} PROPERTIES TIMEOUT 600 LABELS fuzz)
  else()
    add_executable(${name} ${ARGN} ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_main.cc)
    add_test(NAME FuzzReplay.${name} COMMAND ${name} ${corpus})
    set_tests_properties(FuzzReplay.${name} PROPERTIES TIMEOUT 300 LABELS unit)
  endif()
  target_link_libraries(${name} PRIVATE confmap confmap_fuzz_support)
endfunction()

add_subdirectory(confmap)
if(CONFMAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CONFMAP_WITH_ROS)
  add_subdirectory(ros)
endif()
add_subdirectory(apps)
if(CONFMAP_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(CONFMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
