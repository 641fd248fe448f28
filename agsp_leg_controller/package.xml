<?xml version="1.0"?>
<package format="3">
  <name>agsp_leg_controller</name>
  <version>0.1.0</version>
  <description>Per-leg module view (thesis Table 1 observation, action mapping) and the leg controller runtime of the AGSP suite.</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>agsp_msgs</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>
  <build_depend>libtorch-dev</build_depend>
  <depend>yaml-cpp</depend>
  <exec_depend>libopenblas0-pthread</exec_depend>
  <test_depend>rosunit</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
