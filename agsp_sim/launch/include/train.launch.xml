<!-- Training through ROS: num_envs sims (lock-step, throttled by the learner) + the learner node. -->
<launch>
  <arg name="legs" doc="number of legs"/>
  <arg name="method" doc="baseline | agsp"/>
  <arg name="seed" doc="run seed (learner, sims, exploration)"/>
  <arg name="steps" doc="env steps to train (all sims together)"/>
  <arg name="run_dir" doc="run directory (agsp_train layout: config.yaml, metrics.csv, eval.csv, policy.*, checkpoint.bin)"/>
  <arg name="config" doc="YAML file of agsp_train keys"/>
  <arg name="rviz" doc="start rviz with the suite's config (needs a display)"/>
  <arg name="record" doc="rosbag-record the training topics into run_dir/train.bag"/>
  <arg name="num_envs" doc="number of sims feeding the learner"/>
  <arg name="learner_lag" doc="max unacknowledged transitions per sim: 1 = the in-process trainer's update-to-data ratio"/>
  <arg name="resume" doc="continue from run_dir/checkpoint.bin if it exists"/>
  <arg name="sim_machine" doc="machine tag to run the sims on ('' = local; see README)"/>
  <arg name="policy_every" doc="env steps between PolicyUpdates (the controllers act with weights at most this old)"/>

  <!-- Paths given relative to the shell's directory (nodes run in ROS_HOME, not there). -->
  <arg name="run_dir_path" value="$(eval arg('run_dir') if arg('run_dir')[:1] in ('/', '') else env('PWD') + '/' + arg('run_dir'))"/>
  <arg name="config_path" value="$(eval arg('config') if arg('config')[:1] in ('/', '') else env('PWD') + '/' + arg('config'))"/>
  <param name="/use_sim_time" value="$(arg rviz)"/>
  <node pkg="agsp_learner" type="learner_node" name="learner" output="screen" required="true" launch-prefix="stdbuf -oL">
    <param name="run_dir" value="$(arg run_dir_path)"/>
    <param name="config" value="$(arg config_path)"/>
    <param name="legs" value="$(arg legs)"/>
    <param name="method" value="$(arg method)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="steps" value="$(arg steps)"/>
    <param name="resume" value="$(arg resume)"/>
    <param name="policy_every" value="$(arg policy_every)"/>
  </node>
  <include file="$(dirname)/envs.launch.xml">
    <arg name="env_id" value="0"/>
    <arg name="num_envs" value="$(arg num_envs)"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="learner_lag" value="$(arg learner_lag)"/>
    <arg name="viz_every" value="$(eval 1 if arg('rviz') else 50)"/>
    <arg name="machine" value="$(arg sim_machine)"/>
  </include>
  <include if="$(arg rviz)" file="$(dirname)/../view.launch">
    <arg name="ns" value="env0"/>
    <arg name="legs" value="$(arg legs)"/>
    <arg name="publish_description" value="false"/>
  </include>
  <node if="$(arg record)" pkg="agsp_sim" type="record_in_run_dir" name="record" args="$(arg run_dir_path) -O $(arg run_dir_path)/train.bag /transitions /learner/status /learner/policy_update"/>
</launch>
