# Each subcommand is one *_command.cc file that registers itself.
file(GLOB CONFMAP_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(confmap_cli main.cc ${CONFMAP_COMMAND_SOURCES})
set_target_properties(confmap_cli PROPERTIES OUTPUT_NAME confmap)
target_link_libraries(confmap_cli PRIVATE confmap CLI11::CLI11)
if(CONFMAP_WITH_ROS)
  target_link_libraries(confmap_cli PRIVATE confmap_ros)  # run --bag, simulate --format rosbag
endif()
