<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>motion_monitor</name>
  <version>0.1.0</version>
  <description>Motion monitor node: seakeeping criteria (NORDFORSK, MSI, MII, project limits) and operability advice</description>
  <maintainer email="twin@example.com">vessel twin team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- the physics core: a plain Python package in ros_ws/src/vtwin -->
  <exec_depend>vtwin</exec_depend>
  <!-- topic names, recording codec and rclpy plumbing shared with the simulator -->
  <exec_depend>vtwin_recording</exec_depend>
  <exec_depend>vessel_sim</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
