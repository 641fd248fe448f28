#include "agsp_sim/lockstep.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace agsp::sim {

LockstepGate::LockstepGate(int legs, double timeout_s)
    : legs_(legs), timeout_(timeout_s), have_(legs > 0 ? legs : 0, 0), action_(legs > 0 ? 2 * legs : 0, 0.0) {
  if (legs < 1) throw std::invalid_argument("LockstepGate: legs must be >= 1");
  if (!(timeout_s >= 0.0)) throw std::invalid_argument("LockstepGate: timeout must be >= 0 s");
}

void LockstepGate::begin(std::uint32_t episode, std::uint32_t step, double now) {
  episode_ = episode;
  step_ = step;
  opened_ = now;
  received_ = 0;
  std::fill(have_.begin(), have_.end(), 0);
  std::fill(action_.begin(), action_.end(), 0.0);
}

LockstepGate::Verdict LockstepGate::command(int leg, std::uint32_t episode, std::uint32_t step,
                                            double hip, double knee) {
  if (leg < 0 || leg >= legs_) return Verdict::kBadLeg;
  if (episode != episode_) return Verdict::kWrongEpisode;
  if (step != step_) return Verdict::kWrongStep;
  if (!std::isfinite(hip) || !std::isfinite(knee)) return Verdict::kNotFinite;
  if (have_[leg]) return Verdict::kDuplicate;
  have_[leg] = 1;
  ++received_;
  action_[2 * leg] = std::clamp(hip, -1.0, 1.0);
  action_[2 * leg + 1] = std::clamp(knee, -1.0, 1.0);
  return Verdict::kAccepted;
}

std::string LockstepGate::missing() const {
  std::string s;
  for (int i = 0; i < legs_; ++i) {
    if (!have_[i]) s += (s.empty() ? "" : ", ") + std::to_string(i);
  }
  return s;
}

}  // namespace agsp::sim
