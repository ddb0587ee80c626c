<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bob_sim</name>
  <version>0.1.0</version>
  <description>Bob's MuJoCo world, tasks and the simulation node (clock, joint states, TF, state, markers, events; lock-step and real-time), rosbag2 recording, rendering, and the app launch files.</description>
  <maintainer email="bob-maintainers@example.com">Bob maintainers</maintainer>
  <license>Apache-2.0</license>

  <depend>bob_interfaces</depend>
  <depend>bob_description</depend>
  <depend>bob_retarget</depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- not in rosdep: pip install mujoco rosbags imageio -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
