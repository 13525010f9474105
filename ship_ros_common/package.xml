<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_ros_common</name>
  <version>0.1.0</version>
  <description>ROS plumbing shared by the ship nodes: topic names and QoS, stamps, typed parameters, the start-up handshake, the node runner, CDR byte layouts and message conversions.</description>
  <maintainer email="ship-sil@example.com">Ship SIL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ship_core</exec_depend>
  <exec_depend>ship_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
