<!-- One LegControllerNodelet per leg, by recursion: leg `index`, then index + 1 while < legs. -->
<launch>
  <arg name="index" doc="leg index of this controller"/>
  <arg name="legs" doc="number of legs N"/>
  <arg name="manager" doc="nodelet manager to load into"/>
  <arg name="training" doc="explore (uniformly until the first PolicyUpdate, then Gaussian noise)"/>
  <arg name="policy" doc="run directory or policy.json to load at start-up ('' = none)"/>
  <arg name="use_prediction" doc="wait for the AGSP prediction of each state"/>
  <arg name="seed" doc="exploration seed"/>
  <arg name="watchdog_timeout" doc="seconds without state before zero torque"/>
  <arg name="prediction_timeout" default="0.05" doc="seconds to wait for the prediction of a state before using zeros"/>
  <arg name="policy_update_topic" doc="where new weights are announced"/>
  <arg name="disabled_legs" default="" doc="comma-separated legs that get no controller ('' = none)"/>
  <arg name="geometry" default="" doc="YAML with the robot's leg_angles_deg and knee_sign ('' = the policy's body)"/>
  <node unless="$(eval str(arg('index')) in str(arg('disabled_legs')).replace(' ', '').split(','))" pkg="nodelet" type="nodelet" name="leg_$(arg index)" args="load agsp_leg_controller/LegControllerNodelet $(arg manager)" output="screen">
    <param name="leg_index" value="$(arg index)"/>
    <param name="legs" value="$(arg legs)"/>
    <param name="training" value="$(arg training)"/>
    <param name="policy" value="$(arg policy)"/>
    <param name="use_prediction" value="$(arg use_prediction)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
    <param name="prediction_timeout" value="$(arg prediction_timeout)"/>
    <rosparam if="$(eval arg('geometry') != '')" command="load" file="$(arg geometry)"/>
    <remap from="policy_update" to="$(arg policy_update_topic)"/>
  </node>
  <include if="$(eval arg('index') + 1 &lt; arg('legs'))" file="$(dirname)/legs.launch.xml">
    <arg name="index" value="$(eval arg('index') + 1)"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="training" value="$(arg training)"/>
    <arg name="policy" value="$(arg policy)"/>
    <arg name="use_prediction" value="$(arg use_prediction)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="watchdog_timeout" value="$(arg watchdog_timeout)"/>
    <arg name="prediction_timeout" value="$(arg prediction_timeout)"/>
    <arg name="policy_update_topic" value="$(arg policy_update_topic)"/>
    <arg name="disabled_legs" value="$(arg disabled_legs)"/>
    <arg name="geometry" value="$(arg geometry)"/>
  </include>
</launch>
