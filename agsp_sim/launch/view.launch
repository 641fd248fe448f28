<!-- robot_state_publisher + rviz with the suite's config for the sim in namespace `ns`:
       roslaunch agsp_sim view.launch [ns:=env0] [legs:=8]   (start it next to a sim or a bag replay) -->
<launch>
  <arg name="ns" default="env0" doc="namespace of the sim to show (its joint_states); in a multi-env training only env0 publishes TF and the rviz config shows /env0/markers"/>
  <arg name="legs" default="8" doc="number of legs (for robot_description)"/>
  <arg name="publish_description" default="true" doc="set ns/robot_description from the generated URDF"/>
  <arg name="rviz_config" default="$(find agsp_sim)/rviz/agsp.rviz" doc="rviz config file"/>
  <group ns="$(arg ns)">
    <param if="$(arg publish_description)" name="robot_description" command="rosrun agsp_sim agsp_env --legs $(arg legs) --urdf"/>
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher"/>
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
  </group>
</launch>
