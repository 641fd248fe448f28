<!-- num_envs sims in namespaces env0, env1, ... feeding one learner (recursion on env_id). -->
<launch>
  <arg name="env_id" doc="index of this sim"/>
  <arg name="num_envs" doc="number of sims"/>
  <arg name="legs" doc="number of legs"/>
  <arg name="method" doc="baseline | agsp"/>
  <arg name="seed" doc="run seed"/>
  <arg name="learner_lag" doc="lockstep: max unacknowledged transitions per sim"/>
  <arg name="viz_every" doc="publish joint_states, tf and markers every k steps"/>
  <arg name="machine" default="" doc="machine tag for the sims ('' = local)"/>
  <group ns="env$(arg env_id)">
    <param name="robot_description" command="rosrun agsp_sim agsp_env --legs $(arg legs) --urdf"/>
    <include file="$(dirname)/sim_stack.launch.xml">
      <arg name="legs" value="$(arg legs)"/>
      <arg name="method" value="$(arg method)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="env_id" value="$(arg env_id)"/>
      <arg name="training" value="true"/>
      <arg name="learner_lag" value="$(arg learner_lag)"/>
      <arg name="viz_every" value="$(arg viz_every)"/>
      <arg name="publish_clock" value="$(eval arg('env_id') == 0)"/>
      <arg name="watchdog_timeout" value="60.0"/>
      <arg name="prediction_timeout" value="2.0"/>
      <arg name="command_timeout" value="5.0"/>
      <arg name="machine" value="$(arg machine)"/>
    </include>
  </group>
  <include if="$(eval arg('env_id') + 1 &lt; arg('num_envs'))" file="$(dirname)/envs.launch.xml">
    <arg name="env_id" value="$(eval arg('env_id') + 1)"/>
    <arg name="num_envs" value="$(arg num_envs)"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="learner_lag" value="$(arg learner_lag)"/>
    <arg name="viz_every" value="$(arg viz_every)"/>
    <arg name="machine" value="$(arg machine)"/>
  </include>
</launch>
