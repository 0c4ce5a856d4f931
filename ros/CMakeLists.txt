# ROS 1 shells over the pipeline: bag input and output (confmap_ros, linked by the CLI) and the
# live mapping node. Debian installs ROS under /usr, so headers and libraries are found directly,
# without catkin.
set(confmap_ros_include_dirs)
foreach(dir pluginlib class_loader ament_index_cpp rcpputils rcutils xmlrpcpp)
  if(IS_DIRECTORY /usr/include/${dir})
    list(APPEND confmap_ros_include_dirs /usr/include/${dir})
  endif()
endforeach()
set(confmap_ros_libraries)
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common class_loader console_bridge cv_bridge tf2)
  find_library(confmap_ros_lib_${lib} ${lib} REQUIRED)
  list(APPEND confmap_ros_libraries ${confmap_ros_lib_${lib}})
endforeach()

# The message conversions (what the live node needs: the Mapper, no jobs) and, above them, the
# bag reader and writer (the run job and the simulator).
add_library(confmap_ros_messages STATIC messages.cc)
target_include_directories(confmap_ros_messages SYSTEM PUBLIC ${confmap_ros_include_dirs})
target_link_libraries(confmap_ros_messages PUBLIC confmap_pipeline ${confmap_ros_libraries})
target_compile_definitions(confmap_ros_messages PUBLIC CONFMAP_WITH_ROS=1)
add_library(confmap_ros STATIC bag_run.cc)
target_link_libraries(confmap_ros PUBLIC confmap_ros_messages confmap_jobs)

confmap_add_test(ros_test LABEL ros bag_run_test.cc bag_depth_test.cc)
if(TARGET ros_test)
  target_link_libraries(ros_test PRIVATE confmap_ros)
  target_compile_definitions(ros_test PRIVATE CONFMAP_ROS_PYTHON="/usr/bin/python3"
                             CONFMAP_ROS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
endif()

# The live node: roscpp, message_filters and tf2_ros on top of the bag library's libraries.
set(confmap_node_libraries)
foreach(lib roscpp rosconsole xmlrpcpp message_filters tf2_ros boost_system)
  find_library(confmap_ros_lib_${lib} ${lib} REQUIRED)
  list(APPEND confmap_node_libraries ${confmap_ros_lib_${lib}})
endforeach()
add_executable(confmap_node confmap_node.cc)
target_link_libraries(confmap_node PRIVATE confmap_ros_messages confmap_plan ${confmap_node_libraries})

confmap_add_test(ros_node_test LABEL ros confmap_node_test.cc)
if(TARGET ros_node_test)
  target_link_libraries(ros_node_test PRIVATE confmap_ros ${confmap_node_libraries})
  target_compile_definitions(ros_node_test PRIVATE CONFMAP_NODE_BINARY="$<TARGET_FILE:confmap_node>"
                             CONFMAP_ROSMASTER="/usr/bin/rosmaster")
  add_dependencies(ros_node_test confmap_node)
endif()
