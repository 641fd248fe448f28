#include "agsp_leg_controller/module_view.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace agsp::leg_controller {

std::vector<LegGeometry> legGeometry(const std::vector<double>& angles_deg,
                                     const std::vector<double>& knee_sign) {
  if (angles_deg.size() != knee_sign.size())
    throw std::invalid_argument("legGeometry: " + std::to_string(angles_deg.size()) +
                                " mount angles but " + std::to_string(knee_sign.size()) +
                                " knee signs");
  constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
  std::vector<LegGeometry> g;
  for (std::size_t i = 0; i < angles_deg.size(); ++i)
    g.push_back({angles_deg[i] * kDegToRad, knee_sign[i]});
  return g;
}

ModuleView::ModuleView(const std::vector<LegGeometry>& legs, int neighbours)
    : legs_(legs) {
  const int n = static_cast<int>(legs_.size());
  if (n < 4 || n % 2 != 0) {
    throw std::invalid_argument("ModuleView: the leg count must be even and >= 4, got " + std::to_string(n));
  }
  if (neighbours < 0 || 2 * neighbours + 1 > n) {
    throw std::invalid_argument("ModuleView: " + std::to_string(neighbours) +
                                " neighbours on each side need 2K+1 <= " + std::to_string(n) +
                                " legs");
  }
  for (int k = 0; k < n; ++k) all_offsets_.push_back(k);
  if (neighbours == 0) {
    offsets_ = all_offsets_;
  } else {
    for (int k = 0; k <= neighbours; ++k) offsets_.push_back(k);
    for (int k = 1; k <= neighbours; ++k) offsets_.push_back(-k);
  }
  for (int i = 0; i < n; ++i) {
    if (legs_[i].knee_sign != 1.0 && legs_[i].knee_sign != -1.0) {
      throw std::invalid_argument("ModuleView: knee_sign of leg " + std::to_string(i) + " must be +1 or -1");
    }
    if (!std::isfinite(legs_[i].angle_rad)) {
      throw std::invalid_argument("ModuleView: angle of leg " + std::to_string(i) + " is not finite");
    }
    cos_half_.push_back(std::cos(0.5 * legs_[i].angle_rad));
    sin_half_.push_back(std::sin(0.5 * legs_[i].angle_rad));
    cos_.push_back(std::cos(legs_[i].angle_rad));
    sin_.push_back(std::sin(legs_[i].angle_rad));
  }
}

void ModuleView::checkState(const RobotState& s) const {
  const std::size_t n = legs_.size();
  if (s.hip_angle.size() != n || s.knee_angle.size() != n || s.hip_velocity.size() != n ||
      s.knee_velocity.size() != n) {
    throw std::invalid_argument("ModuleView: the state must carry " + std::to_string(n) +
                                " hip/knee angles and velocities");
  }
}

// Body block in the frame yawed by angle (cos_half/sin_half for the quaternion, c/s for vectors).
void ModuleView::writeBody(const RobotState& s, double ch, double sh, float* out) const {
  const double w = s.quaternion[0], x = s.quaternion[1], y = s.quaternion[2], z = s.quaternion[3];
  // q (x) q_z(angle), q_z = (ch, 0, 0, sh).
  out[0] = static_cast<float>(s.z);
  out[1] = static_cast<float>(w * ch - z * sh);
  out[2] = static_cast<float>(x * ch + y * sh);
  out[3] = static_cast<float>(y * ch - x * sh);
  out[4] = static_cast<float>(w * sh + z * ch);
  for (int k = 0; k < 3; ++k) out[5 + k] = static_cast<float>(s.linear_velocity[k]);
  // Angular velocity from the torso frame into the yawed frame: R_z(-angle) * omega.
  const double c = ch * ch - sh * sh, sn = 2.0 * sh * ch;
  const auto& om = s.angular_velocity;
  out[8] = static_cast<float>(c * om[0] + sn * om[1]);
  out[9] = static_cast<float>(-sn * om[0] + c * om[1]);
  out[10] = static_cast<float>(om[2]);
}

void ModuleView::writeJoints(const RobotState& s, int first_leg, const std::vector<int>& offsets,
                             float* out) const {
  const int n = legs();
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    const int j = ((first_leg + offsets[k]) % n + n) % n;
    const double sign = legs_[j].knee_sign;
    out[4 * k + 0] = static_cast<float>(s.hip_angle[j]);
    out[4 * k + 1] = static_cast<float>(sign * s.knee_angle[j]);
    out[4 * k + 2] = static_cast<float>(s.hip_velocity[j]);
    out[4 * k + 3] = static_cast<float>(sign * s.knee_velocity[j]);
  }
}

void ModuleView::legObservation(const RobotState& s, int leg, const double* dv, float* out) const {
  if (leg < 0 || leg >= legs()) {
    throw std::out_of_range("ModuleView: leg index " + std::to_string(leg) + " outside [0, " +
                            std::to_string(legs()) + ")");
  }
  checkState(s);
  writeBody(s, cos_half_[leg], sin_half_[leg], out);
  writeJoints(s, leg, offsets_, out + kBodyDim);
  float* p = out + kBodyDim + kJointDimPerLeg * legsObserved();
  for (int k = 0; k < kPredictionDim; ++k) p[k] = dv ? static_cast<float>(dv[k]) : 0.0f;
}

void ModuleView::allLegObservations(const RobotState& s, const double* dv, float* out) const {
  for (int i = 0; i < legs(); ++i) legObservation(s, i, dv, out + static_cast<std::size_t>(i) * obsDim());
}

void ModuleView::centralizedObservation(const RobotState& s, float* out) const {
  checkState(s);
  writeBody(s, 1.0, 0.0, out);
  writeJoints(s, 0, all_offsets_, out + kBodyDim);
}

void ModuleView::legActionToEnv(int leg, double hip, double knee, double* env_action) const {
  env_action[2 * leg] = hip;
  env_action[2 * leg + 1] = legs_[leg].knee_sign * knee;
}

void ModuleView::legActionsToEnv(const float* leg_actions, double* env_action) const {
  for (int i = 0; i < legs(); ++i) legActionToEnv(i, leg_actions[2 * i], leg_actions[2 * i + 1], env_action);
}

void ModuleView::envToLegActions(const double* env_action, float* leg_actions) const {
  for (int i = 0; i < legs(); ++i) {
    leg_actions[2 * i] = static_cast<float>(env_action[2 * i]);
    leg_actions[2 * i + 1] = static_cast<float>(legs_[i].knee_sign * env_action[2 * i + 1]);
  }
}

}  // namespace agsp::leg_controller
