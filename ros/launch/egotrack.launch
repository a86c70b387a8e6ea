<!-- egotrack_node on one camera (docs/ros.md has the topics and parameters).
     roslaunch egotrack egotrack.launch image:=/camera/image_raw
     Every key of `egotrack config -\-dump` is a private parameter of the same path
     (filter.n_max is ~filter/n_max); ~config names a YAML file read first. -->
<launch>
  <arg name="image" default="/camera/image_raw" doc="the sensor_msgs/Image topic"/>
  <arg name="camera_info" default="/camera/camera_info" doc="its sensor_msgs/CameraInfo (for ego.kind epipolar)"/>
  <arg name="imu" default="/imu/data" doc="sensor_msgs/Imu, integrated into the epipolar prior"/>
  <arg name="config" default="" doc="a YAML configuration file (egotrack config -\-dump writes one)"/>
  <arg name="output" default="screen"/>

  <node pkg="egotrack" type="egotrack_node" name="egotrack" output="$(arg output)">
    <remap from="image" to="$(arg image)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
    <remap from="imu" to="$(arg imu)"/>
    <param name="config" value="$(arg config)"/>
    <param name="image_transport" value="raw"/>
    <!-- Keys as parameters, for example:
    <param name="filter/n_max" value="4000"/>
    <param name="ego/kind" value="epipolar"/> -->
  </node>
</launch>
