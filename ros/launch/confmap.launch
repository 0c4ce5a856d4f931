<!-- confmap_node and RViz. Remap the stereo topics to your driver's and name the world frame your
     VIO publishes on /tf (or pose_source:=odom with an odometry topic):
       ROS_PACKAGE_PATH=$PWD:$ROS_PACKAGE_PATH roslaunch confmap confmap.launch stereo:=/stereo
     A depth camera instead (docs/depth_input.md), e.g. the simulator's depth bag or a ZED:
       roslaunch confmap confmap.launch input:=depth depth:=/depth confidence:=/confidence/image -->
<launch>
  <arg name="stereo" default="/stereo" doc="namespace holding left/ and right/ image_raw and camera_info"/>
  <arg name="input" default="stereo" doc="stereo, or depth (a depth camera or network)"/>
  <arg name="depth" default="/depth" doc="depth mode: namespace holding image (32FC1 m or 16UC1 mm) and camera_info"/>
  <arg name="confidence" default="/confidence/image" doc="depth mode: the depth's confidence (32FC1), if any"/>
  <arg name="confidence_convention" default="unit" doc="unit ([0, 1]) or zed (0-100, lower = more confident)"/>
  <arg name="world_frame" default="world"/>
  <arg name="pose_source" default="tf" doc="tf or odom"/>
  <arg name="odom" default="/odom" doc="nav_msgs/Odometry topic when pose_source is odom"/>
  <arg name="preset" default="realtime" doc="realtime, quality or paper (paper needs mapper/stereo/raft/weights)"/>
  <arg name="config" default="" doc="YAML of the Mapper's keys, as confmap defaults run prints them under mapper:"/>
  <arg name="publish_period" default="1.0" doc="seconds between mesh, voxel and ESDF updates"/>
  <arg name="esdf" default="true"/>
  <arg name="rviz" default="true"/>

  <node name="confmap_node" pkg="confmap" type="confmap_node" output="screen" required="true">
    <remap from="left/image_raw" to="$(arg stereo)/left/image_raw"/>
    <remap from="right/image_raw" to="$(arg stereo)/right/image_raw"/>
    <remap from="left/camera_info" to="$(arg stereo)/left/camera_info"/>
    <remap from="right/camera_info" to="$(arg stereo)/right/camera_info"/>
    <remap from="depth/image" to="$(arg depth)/image"/>
    <remap from="depth/camera_info" to="$(arg depth)/camera_info"/>
    <remap from="confidence/image" to="$(arg confidence)"/>
    <remap from="odom" to="$(arg odom)"/>
    <param name="input" value="$(arg input)"/>
    <param name="confidence_convention" value="$(arg confidence_convention)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="pose_source" value="$(arg pose_source)"/>
    <param name="preset" value="$(arg preset)"/>
    <param name="config" value="$(arg config)"/>
    <param name="publish_period" value="$(arg publish_period)"/>
    <param name="mapper/esdf/enabled" value="$(arg esdf)"/>
  </node>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(dirname)/../confmap.rviz"/>
</launch>
