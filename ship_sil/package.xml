<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_sil</name>
  <version>0.1.0</version>
  <description>SIL orchestration: scenarios, the offline closed loop, ROS domain isolation and the smoke nodes.</description>
  <maintainer email="ship-sil@example.com">Ship SIL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ship_controller</exec_depend>
  <exec_depend>ship_core</exec_depend>
  <exec_depend>ship_interfaces</exec_depend>
  <exec_depend>ship_planner</exec_depend>
  <exec_depend>ship_plant</exec_depend>
  <exec_depend>ship_ros_common</exec_depend>
  <exec_depend>ship_vessel_driver</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-backports-zstd</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-websocket</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
