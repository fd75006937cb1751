<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vtwin_viewer</name>
  <version>0.1.0</version>
  <description>Rerun viewer of the vessel motion digital twin: recordings to .rrd, the live viewer node, diagnosis plots as .rrd.</description>
  <maintainer email="twin@example.com">vessel twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>vtwin</exec_depend>
  <exec_depend>vtwin_recording</exec_depend>
  <exec_depend>vessel_sim</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
