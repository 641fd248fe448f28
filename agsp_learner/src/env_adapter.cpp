#include "agsp_learner/env_adapter.h"

#include <stdexcept>

namespace agsp::learner {

leg_controller::ModuleView makeModuleView(const std::vector<sim::LegInfo>& legs, int neighbours) {
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  std::vector<leg_controller::LegGeometry> geometry;
  for (const auto& leg : legs) geometry.push_back({leg.angle_deg * kDegToRad, leg.knee_sign});
  return leg_controller::ModuleView(geometry, neighbours);
}

void toRobotState(const sim::AntState& in, leg_controller::RobotState* out) {
  out->z = in.position[2];
  out->quaternion = in.quaternion;
  out->linear_velocity = in.linear_velocity;
  out->angular_velocity = in.angular_velocity;
  out->hip_angle = in.hip_angle;  // vector assignment reuses capacity
  out->knee_angle = in.knee_angle;
  out->hip_velocity = in.hip_velocity;
  out->knee_velocity = in.knee_velocity;
}

AgentKind agentKindOf(const std::string& method) {
  if (method == "baseline" || method == "agsp") return AgentKind::kModules;
  if (method == "centralized") return AgentKind::kCentralized;
  throw std::invalid_argument("method must be baseline|agsp|centralized, got '" + method + "'");
}

AgentInterface::AgentInterface(const std::vector<sim::LegInfo>& legs, AgentKind kind,
                               int neighbours)
    : kind_(kind), view_(makeModuleView(legs, neighbours)) {}

void AgentInterface::observe(const sim::AntState& s, const double* dv, float* obs) {
  toRobotState(s, &state_);
  if (kind_ == AgentKind::kModules) {
    view_.allLegObservations(state_, dv, obs);
  } else {
    view_.centralizedObservation(state_, obs);
  }
}

void AgentInterface::toEnv(const float* act, double* env_action) const {
  view_.legActionsToEnv(act, env_action);  // centralized: the same 2N layout, leg by leg
}

void AgentInterface::fromEnv(const double* env_action, float* act) const { view_.envToLegActions(env_action, act); }

}  // namespace agsp::learner
