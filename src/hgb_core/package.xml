<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hgb_core</name>
  <version>0.1.0</version>
  <description>ROS-free base of the hybrid gas bearing rig toolkit: interface constants, probe-block codec, modal conventions, strategy grammar, the paper's constants, CLI guard, errors, sensor-backend protocol.</description>
  <maintainer email="hgb-rig@example.org">HGB rig toolkit developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend version_gte="1.26">python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
