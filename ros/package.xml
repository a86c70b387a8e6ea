<?xml version="1.0"?>
<package format="2">
  <name>egotrack</name>
  <version>0.1.0</version>
  <description>egotrack_node: tracks objects that move on their own in images from a moving camera.</description>
  <maintainer email="egotrack@example.org">egotrack</maintainer>
  <license>MIT</license>
  <buildtool_depend>cmake</buildtool_depend>
  <depend>roscpp</depend>
  <depend>image_transport</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <export><build_type>cmake</build_type></export>
</package>
