<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ship_trials</name>
  <version>0.1.0</version>
  <description>Boat-side trial node: runs a trial set of open-loop manoeuvres (speed steps, turning circles, zig-zags, pull-out) from odometry, commanding cmd_wrench and publishing each phase as it starts, under the safety rules of ship_core.trials (geofence, speed and time limits, stale odometry, zero thrust on every way out).</description>
  <maintainer email="ship-sil@example.com">Ship SIL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ship_core</exec_depend>
  <exec_depend>ship_ros_common</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ship_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
