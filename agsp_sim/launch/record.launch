<!-- Record the training topics of a running ROS training (or eval) into a bag:
       roslaunch agsp_sim record.launch bag:=ant8.bag   (relative to the shell's directory) -->
<launch>
  <arg name="bag" default="$(env PWD)/agsp_training.bag" doc="output bag file"/>
  <!-- rosbag runs in ROS_HOME: a relative bag:= is made absolute against the shell's directory. -->
  <arg name="bag_path" value="$(eval arg('bag') if arg('bag')[:1] in ('/', '') else env('PWD') + '/' + arg('bag'))"/>
  <arg name="topics" default="/transitions /learner/status /learner/policy_update" doc="topics to record"/>
  <node pkg="rosbag" type="record" name="record" args="-O $(arg bag_path) $(arg topics)" output="screen"/>
</launch>
