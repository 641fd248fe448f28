<!-- One simulated ant with its modules, in the current namespace, all in one nodelet manager
     (per-step messages pass as shared pointers): sim, predictor (method agsp), N controllers. -->
<launch>
  <arg name="legs" doc="number of legs N (even, >= 4)"/>
  <arg name="method" doc="baseline | agsp"/>
  <arg name="seed" doc="episode seed of the sim, exploration seed of the controllers"/>
  <arg name="env_id" doc="index of this sim among several feeding one learner"/>
  <arg name="mode" default="lockstep" doc="lockstep | free"/>
  <arg name="real_time_factor" default="1.0" doc="free mode: sim seconds per wall second"/>
  <arg name="training" doc="controllers explore"/>
  <arg name="policy" default="" doc="policy to load at start-up ('' = wait for PolicyUpdates)"/>
  <arg name="learner_lag" default="0" doc="lockstep: max unacknowledged transitions (0 = do not wait for a learner)"/>
  <arg name="viz_every" default="1" doc="publish joint_states, tf and markers every k steps"/>
  <arg name="publish_clock" default="true" doc="publish /clock and tf odom -> torso (one sim only)"/>
  <arg name="command_timeout" default="0.5" doc="seconds to wait for a leg's command before zero torque"/>
  <arg name="watchdog_timeout" default="0.5" doc="controllers: seconds without state before zero torque"/>
  <arg name="prediction_timeout" default="0.05" doc="controllers: seconds to wait for the prediction of a state before using zeros"/>
  <arg name="max_episodes" default="0" doc="stop after this many episodes (0 = run forever)"/>
  <arg name="log_episodes" default="false" doc="log each finished episode's return, length and end"/>
  <arg name="machine" default="" doc="name of a machine tag to run this sim on ('' = local)"/>
  <arg name="disabled_legs" default="" doc="comma-separated legs whose motors give no torque from disabled_from_step of every episode ('' = none)"/>
  <arg name="disabled_from_step" default="0" doc="first step of every episode the disabled legs do not act in"/>
  <arg name="use_prediction" value="$(eval arg('method') == 'agsp')"/>

  <node pkg="nodelet" type="nodelet" name="manager" args="manager" output="screen" machine="$(arg machine)">
    <param name="num_worker_threads" value="4"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="sim" args="load agsp_sim/SimNodelet manager" output="screen" machine="$(arg machine)">
    <param name="legs" value="$(arg legs)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="env_id" value="$(arg env_id)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="learner_lag" value="$(arg learner_lag)"/>
    <param name="wait_for_prediction" value="$(arg use_prediction)"/>
    <param name="viz_every" value="$(arg viz_every)"/>
    <param name="publish_clock" value="$(arg publish_clock)"/>
    <param name="publish_tf" value="$(arg publish_clock)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
    <param name="max_episodes" value="$(arg max_episodes)"/>
    <param name="log_episodes" value="$(arg log_episodes)"/>
    <rosparam param="disabled_legs" subst_value="true">[$(arg disabled_legs)]</rosparam>
    <param name="disabled_from_step" value="$(arg disabled_from_step)"/>
    <remap from="transitions" to="/transitions"/>
    <remap from="learner_ack" to="/learner/ack"/>
    <remap from="learner_status" to="/learner/status"/>
  </node>
  <node if="$(arg use_prediction)" pkg="nodelet" type="nodelet" name="predictor" args="load agsp_predictor/PredictorNodelet manager" output="screen" machine="$(arg machine)">
    <param name="legs" value="$(arg legs)"/>
    <param name="policy" value="$(arg policy)"/>
    <rosparam command="load" file="$(find agsp_sim)/config/geometry_$(arg legs).yaml"/>
    <remap from="policy_update" to="/learner/policy_update"/>
  </node>
  <include file="$(dirname)/legs.launch.xml">
    <arg name="index" value="0"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="manager" value="manager"/>
    <arg name="training" value="$(arg training)"/>
    <arg name="policy" value="$(arg policy)"/>
    <arg name="use_prediction" value="$(arg use_prediction)"/>
    <arg name="seed" value="$(eval arg('seed') * 100 + arg('env_id'))"/>
    <arg name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
    <arg name="prediction_timeout" value="$(arg prediction_timeout)"/>
    <arg name="policy_update_topic" value="/learner/policy_update"/>
    <!-- The sim's body: a local-view policy of another leg count runs on it. -->
    <arg name="geometry" value="$(find agsp_sim)/config/geometry_$(arg legs).yaml"/>
  </include>
</launch>
