# The ROS tests (ctest --preset ros): each starts its own rosmaster on a free port.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(nlohmann_json REQUIRED)

add_executable(test_ros_node test_ros_node.cpp)
target_link_libraries(test_ros_node PRIVATE egotrack_ros egotrack_msgs GTest::gtest_main opencv_imgcodecs nlohmann_json::nlohmann_json
  egotrack_warnings)
target_compile_definitions(test_ros_node PRIVATE
  EGOTRACK_BINARY_DIR="${PROJECT_BINARY_DIR}"
  EGOTRACK_CLI="$<TARGET_FILE:egotrack-cli>"
  EGOTRACK_NODE="$<TARGET_FILE:egotrack_node>")
add_dependencies(test_ros_node egotrack-cli egotrack_node)
# One process for the whole suite: the master and ros::init are set up once.
add_test(NAME ros_node COMMAND test_ros_node)
set_tests_properties(ros_node PROPERTIES TIMEOUT 300 LABELS ros WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# The throughput measurement's publisher (docs/ros/measure_rate.sh), not a test.
add_executable(egotrack_ros_rate rate_publisher.cpp)
target_link_libraries(egotrack_ros_rate PRIVATE egotrack_ros egotrack_msgs opencv_imgcodecs nlohmann_json::nlohmann_json egotrack_warnings)
target_compile_definitions(egotrack_ros_rate PRIVATE
  EGOTRACK_BINARY_DIR="${PROJECT_BINARY_DIR}"
  EGOTRACK_CLI="$<TARGET_FILE:egotrack-cli>"
  EGOTRACK_NODE="$<TARGET_FILE:egotrack_node>")
set_target_properties(test_ros_node egotrack_ros_rate PROPERTIES CXX_STANDARD 17)
