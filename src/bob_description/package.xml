<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bob_description</name>
  <version>0.1.0</version>
  <description>Bob's body: one specification (config/bob.yaml) from which the URDF (ROS, RViz) and the MJCF (MuJoCo) are generated, forward kinematics over the URDF, and an RViz configuration.</description>
  <maintainer email="bob-maintainers@example.com">Bob maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>urdfdom_py</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <!-- MuJoCo is not in rosdep: pip install mujoco (see README) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
