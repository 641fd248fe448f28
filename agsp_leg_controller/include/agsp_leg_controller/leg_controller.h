#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agsp_leg_controller/module_view.h"
#include "agsp_leg_controller/plausibility.h"
#include "agsp_leg_controller/policy_runtime.h"

namespace agsp::leg_controller {

/// \brief A loaded policy and the module view of its robot (swapped together).
struct LoadedPolicy {
  std::unique_ptr<PolicyRuntime> runtime;
  std::unique_ptr<ModuleView> view;
  /// \brief Loads and checks a policy for leg `leg` of a decentralized controller: throws
  /// std::runtime_error for a centralized policy, a leg index outside the body's legs, or
  /// an observation size other than the module view's (11 + 4N + 3).
  ///
  /// `robot`: the body's geometry (empty: the policy's own, the body it was trained on). A
  /// local-view policy runs on any body with 2K+1 <= N legs; a full-view or an agsp policy
  /// (its predictor reads whole-body tokens) only on its own body, so another geometry is
  /// refused by name.
  static std::shared_ptr<const LoadedPolicy> load(const std::string& path, int leg,
                                                  const std::vector<LegGeometry>& robot = {});
  /// \brief Throws std::runtime_error unless the policy's method fits how the controller feeds
  /// its prediction slots: an agsp policy was trained on the AGSP prediction there (zeros only
  /// until the first prediction of an episode), a baseline policy on zeros, so running either
  /// with the other input is a gait it never learned.
  static void requirePredictionInput(const PolicyInfo& info, bool use_prediction,
                                     const std::string& path);
};

/// \brief One leg module's control law, without ROS: observation -> shared actor -> command.
///
/// Before a policy is set, training mode explores uniformly in [-1, 1] (the trainer's warm-up)
/// and deployment mode commands zero torque. With a policy: the module view's observation of
/// this leg, the actor, Gaussian exploration noise in training mode, clamp to [-1, 1], and the
/// knee sign back to MuJoCo's. A non-finite state or prediction, and a state outside
/// Options::limits (checkPlausible), is rejected (zero torque), with or without a policy.
/// setPolicy() and setExplorationNoise() may be called from another thread: compute() takes
/// the pointer and the noise atomically and never waits for a load.
class LegController {
 public:
  struct Options {
    int leg = 0;
    bool training = false;
    double exploration_noise = 0.1;  ///< until setExplorationNoise() (the learner's value)
    std::uint64_t seed = 0;
    PlausibilityLimits limits;  ///< beyond these a finite state is a fault, not a state
  };
  /// \brief The outcome of compute(): efforts in MuJoCo's joint sign, in [-1, 1].
  struct Command {
    double hip = 0.0, knee = 0.0;
    bool accepted = false;  ///< false: input rejected, zero torque
    bool from_policy = false;
    std::string error;      ///< why the input was rejected
    Implausible implausible;  ///< set when the state failed the plausibility check
  };
  explicit LegController(const Options& o);
  void setPolicy(std::shared_ptr<const LoadedPolicy> p);
  std::shared_ptr<const LoadedPolicy> policy() const;
  /// \brief The standard deviation of training mode's Gaussian noise from now on; throws
  /// std::invalid_argument unless finite and >= 0 (the old value stays).
  void setExplorationNoise(double stddev);
  double explorationNoise() const { return exploration_noise_.load(); }
  /// \brief dv: the 3 predicted dV values (world frame) or null for zeros.
  Command compute(const RobotState& s, const double* dv);
  /// \brief The exploration stream of episode `episode`: seeded from (seed, leg, episode), so a
  /// resumed training, whose sims continue the episode count, explores anew instead of
  /// repeating its first episodes' noise, and a run is reproducible episode by episode.
  void startEpisode(std::uint32_t episode);
  const Options& options() const { return options_; }

 private:
  Options options_;
  std::shared_ptr<const LoadedPolicy> policy_;  // accessed with std::atomic_load/store
  std::atomic<double> exploration_noise_;
  std::mt19937_64 rng_;
  std::vector<float> obs_;
  float out_[2] = {0, 0};
};

}  // namespace agsp::leg_controller
