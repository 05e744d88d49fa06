<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hgb_identification</name>
  <version>0.1.0</version>
  <description>Modal identification (natural frequencies, damping factors, whirl) of the rotor from the probe signals, online and offline.</description>
  <maintainer email="hgb-rig@example.org">HGB rig toolkit developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>hgb_core</exec_depend>
  <exec_depend>hgb_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend version_gte="3.8">python3-matplotlib</exec_depend>
  <exec_depend version_gte="1.26">python3-numpy</exec_depend>
  <exec_depend version_gte="1.11">python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
