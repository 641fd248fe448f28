<?xml version="1.0"?>
<package format="3">
  <name>agsp_learner</name>
  <version>0.1.0</version>
  <description>TD3 with A-CTDE pooling, the centralized baseline, training, evaluation and benchmarks of the AGSP suite.</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>agsp_msgs</depend>
  <depend>agsp_sim</depend>
  <depend>agsp_leg_controller</depend>
  <depend>agsp_predictor</depend>
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <build_depend>libmujoco-dev</build_depend>
  <build_depend>libtorch-dev</build_depend>
  <exec_depend>libopenblas0-pthread</exec_depend>
  <depend>yaml-cpp</depend>
  <test_depend>rosunit</test_depend>
</package>
