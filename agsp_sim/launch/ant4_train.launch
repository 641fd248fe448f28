<!-- Train the 4-leg ant through ROS (headless by default):
       roslaunch agsp_sim ant4_train.launch [method:=agsp|baseline] [seed:=0] [steps:=300000] [rviz:=true] [num_envs:=2]
     Progress: the learner's log and /learner/status (agsp_msgs/TrainingStatus). -->
<launch>
  <arg name="method" default="agsp" doc="baseline | agsp (decentralized modules; centralized runs only in agsp_train)"/>
  <arg name="seed" default="0" doc="run seed"/>
  <arg name="steps" default="300000" doc="env steps to train (all sims together)"/>
  <arg name="run_dir" default="$(dirname)/../../runs/ros_ant4_$(arg method)_seed$(arg seed)" doc="run directory (agsp_train layout)"/>
  <arg name="config" default="$(find agsp_learner)/config/default.yaml" doc="YAML file of agsp_train keys ('' = defaults)"/>
  <arg name="rviz" default="false" doc="show the training ant in rviz (needs a display)"/>
  <arg name="record" default="false" doc="rosbag-record /transitions, /learner/status, /learner/policy_update into run_dir/train.bag"/>
  <arg name="num_envs" default="1" doc="number of sims feeding the one learner"/>
  <arg name="learner_lag" default="1" doc="max unacknowledged transitions per sim (1 = agsp_train's update-to-data ratio)"/>
  <arg name="resume" default="true" doc="continue from run_dir/checkpoint.bin if there is one"/>
  <arg name="sim_machine" default="local" doc="machine tag (declared in an including launch file) to run the sims on; local = this machine"/>
  <arg name="policy_every" default="100" doc="env steps between PolicyUpdates: agsp_train acts with the newest actor at every step, the controllers with weights at most this many steps old"/>
  <include file="$(dirname)/include/train.launch.xml">
    <arg name="legs" value="4"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="steps" value="$(arg steps)"/>
    <arg name="run_dir" value="$(arg run_dir)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="num_envs" value="$(arg num_envs)"/>
    <arg name="learner_lag" value="$(arg learner_lag)"/>
    <arg name="resume" value="$(arg resume)"/>
    <arg name="sim_machine" value="$(eval '' if arg('sim_machine') == 'local' else arg('sim_machine'))"/>
    <arg name="policy_every" value="$(arg policy_every)"/>
  </include>
</launch>
