<?xml version="1.0"?>
<package format="3">
  <name>agsp_predictor</name>
  <version>0.1.0</version>
  <description>Global state predictors of the AGSP suite: the attention-based predictor (AGSP), naive and classical baselines.</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>agsp_msgs</depend>
  <depend>roscpp</depend>
  <build_depend>libtorch-dev</build_depend>
  <exec_depend>libopenblas0-pthread</exec_depend>
  <test_depend>rosunit</test_depend>
</package>
