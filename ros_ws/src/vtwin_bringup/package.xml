<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vtwin_bringup</name>
  <version>0.1.0</version>
  <description>The vessel twin's command line (vtwin) and launch: simulator, motion monitor, recorder and viewer together</description>
  <maintainer email="twin@example.com">vessel twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>vtwin</exec_depend>
  <exec_depend>vtwin_recording</exec_depend>
  <exec_depend>vessel_sim</exec_depend>
  <exec_depend>motion_monitor</exec_depend>
  <exec_depend>vtwin_viewer</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
