<?xml version="1.0"?>
<package format="3">
  <name>agsp_msgs</name>
  <version>0.1.0</version>
  <description>Messages and services of the AGSP suite (modular legged control with attention-based global state prediction).</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>roscpp</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>rosunit</test_depend>
</package>
