<?xml version="1.0"?>
<package format="3">
  <name>agsp_predictor</name>
  <version>0.1.0</version>
  <description>Everything AGSP: the token feed, the DvPredictor family (the attention-based transformer, the Kalman baseline, naive predictors), their training, export/import, the predictor nodelet and the predictor study CLI.</description>
  <maintainer email="agsp-dev@agsp-robotics.org">AGSP developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>agsp_msgs</depend>
  <depend>agsp_leg_controller</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>yaml-cpp</depend>
  <build_depend>libtorch-dev</build_depend>
  <exec_depend>libopenblas0-pthread</exec_depend>
  <test_depend>rosunit</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
