<!-- Record the training topics of a running ROS training (or eval) into a bag:
       roslaunch agsp_sim record.launch bag:=/tmp/ant8.bag -->
<launch>
  <arg name="bag" default="$(env PWD)/agsp_training.bag" doc="output bag file"/>
  <arg name="topics" default="/transitions /learner/status /learner/policy_update" doc="topics to record"/>
  <node pkg="rosbag" type="record" name="record" args="-O $(arg bag) $(arg topics)" output="screen"/>
</launch>
