<!-- Learn offline from a bag of agsp_msgs/Transition, as fast as it can be read:
       roslaunch agsp_sim replay_train.launch bag:=/tmp/ant4.bag legs:=4 method:=baseline run_dir:=/tmp/from_bag -->
<launch>
  <arg name="bag" doc="bag file with agsp_msgs/Transition messages (e.g. from record.launch)"/>
  <arg name="legs" default="8" doc="number of legs of the recorded sim"/>
  <arg name="method" default="agsp" doc="baseline | agsp"/>
  <arg name="seed" default="0" doc="learner seed"/>
  <arg name="steps" default="500000" doc="stop after this many transitions (the bag may end first)"/>
  <arg name="run_dir" default="$(dirname)/../../runs/bag_ant$(arg legs)_$(arg method)_seed$(arg seed)" doc="run directory (agsp_train layout)"/>
  <arg name="config" default="$(find agsp_learner)/config/default.yaml" doc="YAML file of agsp_train keys"/>
  <arg name="resume" default="true" doc="continue from run_dir/checkpoint.bin if there is one"/>
  <!-- Everything in one group: listing the arguments (roslaunch's ros-args option) then does not
       evaluate the paths below, which need a bag. -->
  <group>
    <!-- Paths given relative to the shell's directory (nodes run in ROS_HOME, not there). -->
    <arg name="bag_path" value="$(eval arg('bag') if arg('bag')[:1] in ('/', '') else env('PWD') + '/' + arg('bag'))"/>
    <arg name="run_dir_path" value="$(eval arg('run_dir') if arg('run_dir')[:1] in ('/', '') else env('PWD') + '/' + arg('run_dir'))"/>
    <arg name="config_path" value="$(eval arg('config') if arg('config')[:1] in ('/', '') else env('PWD') + '/' + arg('config'))"/>
    <node pkg="agsp_learner" type="learner_node" name="learner" output="screen" required="true" launch-prefix="stdbuf -oL">
      <param name="bag" value="$(arg bag_path)"/>
      <param name="run_dir" value="$(arg run_dir_path)"/>
      <param name="config" value="$(arg config_path)"/>
      <param name="legs" value="$(arg legs)"/>
      <param name="method" value="$(arg method)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="steps" value="$(arg steps)"/>
      <param name="resume" value="$(arg resume)"/>
    </node>
  </group>
</launch>
