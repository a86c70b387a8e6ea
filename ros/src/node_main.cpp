// egotrack_node: ROS 1 node around egotrack's Tracker (ros/src/node.hpp has the topics).
#include <cstdio>
#include <exception>

#include <ros/ros.h>

#include "egotrack/core/error.hpp"
#include "node.hpp"

int main(int argc, char** argv) {
  // Line-buffered even into a file (roslaunch's log, a test's): an INFO line shows when said.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  ros::init(argc, argv, "egotrack_node");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  try {
    egotrack_ros::Node node(nh, private_nh);
    ros::spin();
  } catch (const egotrack::ConfigError& e) {
    // The program's message for the same key and value ("egotrack: error: ..."), as a ROS error.
    ROS_FATAL("egotrack_node: error: %s", e.what());
    return 2;
  } catch (const egotrack::InputError& e) {
    ROS_FATAL("egotrack_node: error: %s", e.what());
    return 1;
  } catch (const std::exception& e) {
    ROS_FATAL("egotrack_node: error: %s", e.what());
    return 1;
  }
  return 0;
}
