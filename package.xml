<?xml version="1.0"?>
<!-- Lets roslaunch find confmap_node and ros/launch/confmap.launch when this folder is on
     ROS_PACKAGE_PATH. The build itself is CMake, not catkin (README, "ROS"). -->
<package format="2">
  <name>confmap</name>
  <version>0.1.0</version>
  <description>Uncertainty-aware 3-D mapping with stereo cameras on underwater robots</description>
  <maintainer email="confmap@localhost">confmap</maintainer>
  <license>BSD-3-Clause</license>
  <depend>roscpp</depend>
  <depend>rosbag_storage</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_ros</depend>
  <depend>cv_bridge</depend>
  <depend>message_filters</depend>
  <exec_depend>rviz</exec_depend>
</package>
