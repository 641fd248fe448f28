<library path="lib/libagsp_sim_nodelet">
  <class name="agsp_sim/SimNodelet" type="agsp::sim::SimNodelet" base_class_type="nodelet::Nodelet">
    <description>N-leg MuJoCo ant (AntEnv): lock-step or free-running; publishes state, transitions, /clock, joint_states, tf, markers; reset service.</description>
  </class>
</library>
