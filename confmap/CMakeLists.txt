# One static library for every stage; each stage folder adds its own sources and tests.
add_library(confmap STATIC)
target_include_directories(confmap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(confmap PUBLIC Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp spdlog::spdlog
                      nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(confmap SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

foreach(stage core map tsdf mesh io viz sim eval stereo esdf pipeline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
