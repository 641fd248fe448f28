<!-- Run a trained policy in the sim (free-running at real time by default), optionally in rviz:
       roslaunch agsp_sim eval.launch policy:=results/ant4/agsp/seed0 legs:=4 method:=agsp rviz:=true
     With failed legs (limp from a step of every episode, as agsp_eval's disable-leg 3,5 at step 200):
       roslaunch agsp_sim eval.launch policy:=results/ant8/agsp/seed0 disabled_legs:=3,5 disabled_from_step:=200 -->
<launch>
  <arg name="policy" doc="run directory (or policy.json) of a trained baseline or agsp run"/>
  <arg name="legs" default="8" doc="number of legs of the simulated body (a local-view baseline policy may come from another)"/>
  <arg name="method" default="agsp" doc="method of that policy: baseline | agsp (agsp starts the predictor)"/>
  <arg name="seed" default="0" doc="episode seed"/>
  <arg name="mode" default="free" doc="free (real-time factor) | lockstep (as fast as the controllers answer)"/>
  <arg name="real_time_factor" default="1.0" doc="free mode: sim seconds per wall second"/>
  <arg name="episodes" default="0" doc="stop the sim after this many episodes (0 = run forever)"/>
  <arg name="rviz" default="false" doc="start rviz (needs a display)"/>
  <arg name="disabled_legs" default="" doc="comma-separated legs whose motors go limp (zero torque) at disabled_from_step of every episode ('' = none)"/>
  <arg name="disabled_from_step" default="0" doc="first step of every episode the disabled legs do not act in"/>
  <param name="/use_sim_time" value="true"/>
  <group ns="env0">
    <!-- Paths given relative to the shell's directory (nodes run in ROS_HOME, not there). Inside
         the group: listing the arguments (roslaunch's ros-args option) then needs no policy. -->
    <arg name="policy_path" value="$(eval arg('policy') if arg('policy')[:1] in ('/', '') else env('PWD') + '/' + arg('policy'))"/>
    <param name="robot_description" command="rosrun agsp_sim agsp_env --legs $(arg legs) --urdf"/>
    <include file="$(dirname)/include/sim_stack.launch.xml">
      <arg name="legs" value="$(arg legs)"/>
      <arg name="method" value="$(arg method)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="env_id" value="0"/>
      <arg name="mode" value="$(arg mode)"/>
      <arg name="real_time_factor" value="$(arg real_time_factor)"/>
      <arg name="training" value="false"/>
      <arg name="policy" value="$(arg policy_path)"/>
      <arg name="max_episodes" value="$(arg episodes)"/>
      <arg name="log_episodes" value="true"/>
      <arg name="disabled_legs" value="$(arg disabled_legs)"/>
      <arg name="disabled_from_step" value="$(arg disabled_from_step)"/>
    </include>
  </group>
  <include if="$(arg rviz)" file="$(dirname)/view.launch">
    <arg name="ns" value="env0"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="publish_description" value="false"/>
  </include>
</launch>
