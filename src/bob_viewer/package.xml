<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bob_viewer</name>
  <version>0.1.0</version>
  <description>Bob live in the browser: a viser page drawn from /robot_description, /tf and /markers (as RViz reads them), with controls that publish /skill_select and /task_goal and call /bob/reset; bags played back in the same page; the headless-Chromium check of both.</description>
  <maintainer email="bob-maintainers@example.com">Bob maintainers</maintainer>
  <license>Apache-2.0</license>

  <depend>bob_interfaces</depend>
  <depend>bob_description</depend>
  <depend>bob_sim</depend>
  <depend>bob_policy</depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- not in rosdep: pip install viser (its wheel ships the web client); the check: selenium, Debian's chromium -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
