<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_allocator</name>
  <version>0.1.0</version>
  <description>Boat-side thrust allocation node: cmd_wrench in, one setpoint per thruster out (thrust in newtons or a normalised command), and the wrench those setpoints make; the allocation core is ship_core.allocation.</description>
  <maintainer email="ship-sil@example.com">Ship SIL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ship_core</exec_depend>
  <exec_depend>ship_ros_common</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
