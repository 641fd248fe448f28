<library path="lib/libagsp_leg_controller_nodelets">
  <class name="agsp_leg_controller/LegControllerNodelet" type="agsp::leg_controller::LegControllerNodelet" base_class_type="nodelet::Nodelet">
    <description>One leg module: AntState (+ predicted dV) -> shared TD3 actor -> LegCommand; watchdog, clamping, hot-swapped weights.</description>
  </class>
  <class name="agsp_leg_controller/StateAggregatorNodelet" type="agsp::leg_controller::StateAggregatorNodelet" base_class_type="nodelet::Nodelet">
    <description>Hardware input: sensor_msgs/JointState + nav_msgs/Odometry -> agsp_msgs/AntState.</description>
  </class>
</library>
