<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bob_retarget</name>
  <version>0.1.0</version>
  <description>Motion capture to Bob: BVH reading, skeleton mapping, retargeting, DeepMimic clip import, Bob's clip file format and a retarget node.</description>
  <maintainer email="bob-maintainers@example.com">Bob maintainers</maintainer>
  <license>Apache-2.0</license>

  <depend>bob_interfaces</depend>
  <depend>bob_description</depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
