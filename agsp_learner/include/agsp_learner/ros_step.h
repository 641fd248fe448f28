#pragma once
// A Transition message -> the trainer's addStep() arguments (ROS shells only).
#include <agsp_msgs/Transition.h>
#include <agsp_msgs/validate.h>

#include <cmath>
#include <cstdint>
#include <cstring>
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

/// \brief Checks the serialized bytes of a Transition (a bag record) against the message's
/// layout for `legs` legs before ROS deserializes them: every array length must fit the bytes
/// left and the leg count (N joint values, 2N actions; foot_force and last_action may be empty),
/// and the record must end where the layout does. ROS resizes an array to whatever length the
/// record claims before it reads the values, so one damaged length would otherwise allocate
/// gigabytes before failing. Returns "" when the layout fits, else what is wrong and where.
inline std::string checkTransitionWire(const std::uint8_t* data, std::size_t size, int legs) {
  std::size_t at = 0;
  std::string error;
  const auto need = [&](std::size_t n, const char* what) {
    if (error.empty() && size - at < n)
      error = std::string(what) + " runs past the record's end (byte " + std::to_string(at) + " of " +
              std::to_string(size) + ")";
    return error.empty();
  };
  const auto skip = [&](std::size_t n, const char* what) {
    if (need(n, what)) at += n;
  };
  const auto length = [&](const char* what, std::uint32_t max, bool may_be_empty) {
    std::uint32_t n = 0;
    if (!need(4, what)) return;
    std::memcpy(&n, data + at, 4);
    at += 4;
    if (n > max || (n != max && !(may_be_empty && n == 0))) {
      if (error.empty())
        error = std::string(what) + " claims " + std::to_string(n) + " values, expected " +
                std::to_string(max) + (may_be_empty ? " or 0" : "") + " (byte " +
                std::to_string(at - 4) + ")";
      return;
    }
    skip(8 * static_cast<std::size_t>(n), what);
  };
  const auto header = [&](const char* what) {
    skip(12, what);  // seq, stamp
    std::uint32_t n = 0;
    if (!need(4, what)) return;
    std::memcpy(&n, data + at, 4);
    at += 4;
    if (n > 1024 && error.empty())
      error = std::string(what) + ".frame_id claims " + std::to_string(n) + " bytes (byte " +
              std::to_string(at - 4) + ")";
    skip(n, what);
  };
  const std::uint32_t n = static_cast<std::uint32_t>(legs);
  const auto antState = [&](const char* what) {
    header(what);
    skip(4 + 4 + 2 + 56 + 24 + 24, what);  // episode, step, legs, pose, two vectors
    for (const char* field : {"hip_position", "knee_position", "hip_velocity", "knee_velocity"})
      length((std::string(what) + "." + field).c_str(), n, false);
    length((std::string(what) + ".foot_force").c_str(), n, true);
    length((std::string(what) + ".last_action").c_str(), 2 * n, true);
  };
  header("header");
  skip(2 + 8, "env_id/seq");
  antState("state");
  length("action", 2 * n, false);
  skip(24, "predicted_dv");
  antState("next_state");
  skip(24 + 24 + 5 * 8 + 3, "the step's values");
  if (error.empty() && at != size)
    error = "the record has " + std::to_string(size - at) + " bytes after its last field";
  return error;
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
