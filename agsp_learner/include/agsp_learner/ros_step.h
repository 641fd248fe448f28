#pragma once
// A Transition message -> the trainer's addStep() arguments (ROS shells only).
#include <agsp_msgs/Transition.h>
#include <agsp_msgs/validate.h>

#include <cmath>
#include <string>

#include "agsp_learner/trainer.h"
#include "agsp_sim/ant_env.h"
#include "agsp_sim/ros/conversions.h"

namespace agsp::learner {

/// \brief Checks a transition for a run with `legs` legs; empty when valid, else what is wrong.
/// The next state of a diverged step (non_finite) is not checked: the trainer does not use it.
inline std::string validateTransition(const agsp_msgs::Transition& t, int legs) {
  std::string e = agsp::msgs::validate(t.state, legs);
  if (e.empty() && !t.non_finite) e = agsp::msgs::validate(t.next_state, legs);
  if (!e.empty()) return e;
  if (static_cast<int>(t.action.size()) != 2 * legs) {
    return "Transition.action has " + std::to_string(t.action.size()) + " values, expected " + std::to_string(2 * legs);
  }
  for (double a : t.action) {
    if (!std::isfinite(a)) return "Transition.action is not finite";
  }
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(t.predicted_dv[k]) || !std::isfinite(t.next_predicted_dv[k])) return "Transition prediction is not finite";
  }
  if (!std::isfinite(t.reward)) return "Transition.reward is not finite";
  return {};
}

/// \brief Reused buffers for feeding transitions to a Trainer without reallocating.
struct TransitionFeeder {
  sim::AntState state, next;
  sim::StepResult result;
  /// \brief Feeds a validated transition to `trainer`.
  void feed(const agsp_msgs::Transition& t, Trainer* trainer) {
    sim::fromMsg(t.state, &state);
    if (t.non_finite) {
      // A diverged step: ends its episode as a terminal transition whose next observation is its
      // own and gives the predictor no pair (Trainer::addStep); only the step count is used.
      next = state;
      next.step = t.next_state.step;
    } else {
      sim::fromMsg(t.next_state, &next);
    }
    result.reward = t.reward;
    result.forward = t.forward;
    result.healthy = t.healthy;
    result.ctrl = t.ctrl;
    result.contact = t.contact;
    result.terminated = t.terminated;
    result.truncated = t.truncated;
    result.non_finite = t.non_finite;
    trainer->addStep(t.env_id, state, t.predicted_dv.data(), t.action.data(), next, t.next_predicted_dv.data(), result);
  }
};

}  // namespace agsp::learner
