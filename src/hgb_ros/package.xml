<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hgb_ros</name>
  <version>0.1.0</version>
  <description>The rclpy glue every node of the rig toolkit shares: QoS profiles, parameters with descriptors, /diagnostics status, the spin loop.</description>
  <maintainer email="hgb-rig@example.org">HGB rig toolkit developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>hgb_core</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend version_gte="1.26">python3-numpy</exec_depend>
  <exec_depend>python3-threadpoolctl-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
