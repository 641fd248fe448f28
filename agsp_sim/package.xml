<?xml version="1.0"?>
<package format="3">
  <name>agsp_sim</name>
  <version>0.1.0</version>
  <description>N-leg MuJoCo ant: model generator (MJCF + URDF from one leg spec), AntEnv with gym Ant-v2 semantics, agsp_env CLI.</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>agsp_msgs</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>diagnostic_msgs</depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <build_depend>libmujoco-dev</build_depend>
  <exec_depend>libmujoco-dev</exec_depend>
  <test_depend>liburdfdom-dev</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosbag</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
