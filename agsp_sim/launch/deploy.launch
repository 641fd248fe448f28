<!-- On the robot: state aggregator (JointState + Odometry -> AntState), the predictor (agsp) and
     N controller nodelets with a trained policy; nothing simulated. Commands: leg_commands
     (agsp_msgs/LegCommand, normalized efforts: scale by your actuators' torque limits).
       roslaunch agsp_sim deploy.launch policy:=/path/to/run legs:=8 method:=agsp
     The controllers refuse a policy whose method is not the launch's method. A leg whose
     actuators have failed: disabled_legs:=3 (comma-separated) starts no controller for it;
     the others go on with the same policy (agsp_eval's disable-leg option measures that in the sim).
     The robot's leg geometry (geometry:=, default the suite's ant of that leg count) lets a
     local-view policy trained on another body run on this one (agsp: with pooled predictor
     tokens, agsp_tokens pooled). -->
<launch>
  <arg name="policy" doc="run directory (or policy.json) of a trained baseline or agsp run"/>
  <arg name="legs" default="8" doc="number of legs"/>
  <arg name="method" default="agsp" doc="baseline | agsp (agsp starts the predictor)"/>
  <arg name="joint_states" default="/joint_states" doc="sensor_msgs/JointState topic of the robot"/>
  <arg name="odom" default="/odom" doc="nav_msgs/Odometry topic of the torso (twist in the body frame)"/>
  <arg name="joint_names" default="$(find agsp_sim)/config/joint_names_$(arg legs).yaml" doc="YAML with hip_joints, knee_joints, knee_sign_flip"/>
  <arg name="watchdog_timeout" default="0.1" doc="seconds without state before the controllers command zero torque"/>
  <arg name="control_period" default="0.05" doc="seconds per control step (the policies' 0.05 s); 0 = one step per JointState"/>
  <arg name="disabled_legs" default="" doc="comma-separated legs that get no controller (failed actuators); '' = none"/>
  <arg name="geometry" default="$(find agsp_sim)/config/geometry_$(arg legs).yaml" doc="YAML with the robot's leg_angles_deg and knee_sign (leg order)"/>
  <arg name="use_prediction" value="$(eval arg('method') == 'agsp')"/>
  <!-- Everything in one group: listing the arguments (roslaunch's ros-args option) then does not
       evaluate the paths below, which need a policy. -->
  <group>
    <!-- Paths given relative to the shell's directory (nodes run in ROS_HOME, not there). -->
    <arg name="policy_path" value="$(eval arg('policy') if arg('policy')[:1] in ('/', '') else env('PWD') + '/' + arg('policy'))"/>
    <arg name="geometry_path" value="$(eval arg('geometry') if arg('geometry')[:1] in ('/', '') else env('PWD') + '/' + arg('geometry'))"/>
    <arg name="joint_names_path" value="$(eval arg('joint_names') if arg('joint_names')[:1] in ('/', '') else env('PWD') + '/' + arg('joint_names'))"/>
    <!-- Wall-clock time on the robot: a /use_sim_time left on the parameter server by eval.launch
         would freeze ros::Time without a /clock and blind the aggregator's stale-odometry check. -->
    <param name="/use_sim_time" value="false"/>
    <node pkg="nodelet" type="nodelet" name="manager" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="aggregator" args="load agsp_leg_controller/StateAggregatorNodelet manager" output="screen">
      <param name="legs" value="$(arg legs)"/>
      <param name="control_period" value="$(arg control_period)"/>
      <rosparam command="load" file="$(arg joint_names_path)"/>
      <remap from="joint_states" to="$(arg joint_states)"/>
      <remap from="odom" to="$(arg odom)"/>
    </node>
    <node if="$(arg use_prediction)" pkg="nodelet" type="nodelet" name="predictor" args="load agsp_predictor/PredictorNodelet manager" output="screen">
      <param name="legs" value="$(arg legs)"/>
      <param name="policy" value="$(arg policy_path)"/>
      <rosparam command="load" file="$(arg geometry_path)"/>
    </node>
    <include file="$(dirname)/include/legs.launch.xml">
      <arg name="index" value="0"/>
      <arg name="legs" value="$(arg legs)"/>
      <arg name="manager" value="manager"/>
      <arg name="training" value="false"/>
      <arg name="policy" value="$(arg policy_path)"/>
      <arg name="use_prediction" value="$(arg use_prediction)"/>
      <arg name="seed" value="0"/>
      <arg name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
      <arg name="policy_update_topic" value="policy_update"/>
      <arg name="disabled_legs" value="$(arg disabled_legs)"/>
      <arg name="geometry" value="$(arg geometry_path)"/>
    </include>
  </group>
</launch>
