#pragma once
// rviz markers of the sim (ROS shells only): the step's true and predicted dV, the torso's path.
#include <geometry_msgs/Point.h>
#include <visualization_msgs/MarkerArray.h>

#include <array>
#include <deque>
#include <string>

#include "agsp_sim/lockstep.h"

namespace agsp::sim {

/// \brief Arrow length per unit of dV [m per m/s].
constexpr double kDvArrowScale = 0.5;

/// \brief An arrow from `from` along `dv` (kDvArrowScale m per m/s).
inline visualization_msgs::Marker dvArrow(const std_msgs::Header& header, int id, const char* ns,
                                          const geometry_msgs::Point& from,
                                          const std::array<double, 3>& dv, float r, float g) {
  visualization_msgs::Marker a;
  a.header = header;
  a.ns = ns;
  a.id = id;
  a.type = visualization_msgs::Marker::ARROW;
  a.action = visualization_msgs::Marker::ADD;
  a.pose.orientation.w = 1.0;
  geometry_msgs::Point tip = from;
  tip.x += kDvArrowScale * dv[0];
  tip.y += kDvArrowScale * dv[1];
  tip.z += kDvArrowScale * dv[2];
  a.points = {from, tip};
  a.scale.x = 0.03;
  a.scale.y = 0.06;
  a.scale.z = 0.08;
  a.color.r = r;
  a.color.g = g;
  a.color.a = 1.0;
  return a;
}

/// \brief Markers for state `s` (header: its stamp and frame): the true dV of the step into it
/// (ns "true_dv", green), the prediction that step used ("predicted_dv", red), and `path`
/// ("torso_path").
inline void fillMarkers(const PublishedState& s, const std_msgs::Header& header,
                        const std::deque<geometry_msgs::Point>& path,
                        visualization_msgs::MarkerArray* m) {
  geometry_msgs::Point p;
  p.x = s.state.position[0];
  p.y = s.state.position[1];
  p.z = s.state.position[2];
  m->markers.clear();
  m->markers.push_back(dvArrow(header, 0, "true_dv", p, s.step_true_dv, 0.1f, 0.9f));
  m->markers.push_back(dvArrow(header, 1, "predicted_dv", p, s.step_prediction, 0.9f, 0.1f));
  visualization_msgs::Marker line;
  line.header = header;
  line.ns = "torso_path";
  line.id = 2;
  line.type = visualization_msgs::Marker::LINE_STRIP;
  line.action = visualization_msgs::Marker::ADD;
  line.pose.orientation.w = 1.0;
  line.scale.x = 0.02;
  line.color.b = 1.0;
  line.color.g = 0.6f;
  line.color.a = 1.0;
  line.points.assign(path.begin(), path.end());
  m->markers.push_back(line);
}

}  // namespace agsp::sim
