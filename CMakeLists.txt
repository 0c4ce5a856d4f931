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

if(CONFMAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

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
set(CONFMAP_REAL_DATA_DIR ${PROJECT_SOURCE_DIR}/../shared/real CACHE PATH
    "Real recordings (EuRoC frames, stereo pairs with ground truth, Kalibr files); tests on them skip when absent")
set(CONFMAP_RAFT_REFERENCE_DIR ${PROJECT_SOURCE_DIR}/../shared/raft_stereo CACHE PATH
    "RAFT-Stereo reference outputs (checkpoint, pair, official outputs) for the RAFT tests")

if(CONFMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# confmap_add_test(NAME src...): one GoogleTest executable, its tests registered with CTest.
function(confmap_add_test name)
  if(CONFMAP_BUILD_TESTS)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE confmap confmap_test_support GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

add_subdirectory(confmap)
if(CONFMAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CONFMAP_WITH_ROS)
  add_subdirectory(ros)
endif()
add_subdirectory(apps)
if(CONFMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
