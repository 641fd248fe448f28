#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace agsp::sim {

/// \brief Collects the N leg commands of one control step for a lock-step simulator (no ROS).
///
/// begin() opens a step; command() accepts a leg's (hip, knee) for exactly that episode and
/// step, clamped to [-1, 1]; a non-finite value is refused (the leg stays missing). The episode
/// matters after a reset at step 0: the old episode's step-0 answers are still in flight. The step
/// may go ahead when every leg has answered or when the timeout has passed since begin(); missing
/// legs then get zero torque. Times are seconds on any monotonic clock.
class LockstepGate {
 public:
  /// \brief Throws std::invalid_argument for legs < 1 or a negative timeout.
  LockstepGate(int legs, double timeout_s);
  void begin(std::uint32_t episode, std::uint32_t step, double now);
  /// \brief Result of a command: accepted, or why not.
  enum class Verdict { kAccepted, kWrongEpisode, kWrongStep, kBadLeg, kNotFinite, kDuplicate };
  Verdict command(int leg, std::uint32_t episode, std::uint32_t step, double hip, double knee);
  bool complete() const { return received_ == legs_; }
  /// \brief Number of legs without a command for the open step.
  int missingCount() const { return legs_ - received_; }
  bool timedOut(double now) const { return now - opened_ >= timeout_; }
  /// \brief complete() or timedOut(now).
  bool ready(double now) const { return complete() || timedOut(now); }
  std::uint32_t episode() const { return episode_; }
  std::uint32_t step() const { return step_; }
  int legs() const { return legs_; }
  /// \brief Leg indices without a command yet, e.g. "1, 3".
  std::string missing() const;
  /// \brief The 2N env action (hip_0, knee_0, hip_1, ...); zeros for missing legs.
  const std::vector<double>& action() const { return action_; }

 private:
  int legs_;
  double timeout_;
  std::uint32_t episode_ = 0;
  std::uint32_t step_ = 0;
  double opened_ = 0.0;
  int received_ = 0;
  std::vector<char> have_;
  std::vector<double> action_;
};

}  // namespace agsp::sim
