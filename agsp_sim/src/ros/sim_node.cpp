// Standalone form of agsp_sim/SimNodelet: `rosrun agsp_sim sim_node _legs:=4` (own process).
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "agsp_sim");
  nodelet::Loader loader;
  const nodelet::M_string remap(ros::names::getRemappings());
  const nodelet::V_string args(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "agsp_sim/SimNodelet", remap, args)) {
    ROS_FATAL("could not load agsp_sim/SimNodelet (see the error above)");
    return 1;
  }
  ros::spin();
  return 0;
}
