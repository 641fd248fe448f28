#pragma once

#include <iosfwd>
#include <limits>

namespace agsp::learner {

/// \brief Chooses the policy a run exports by its worst training episode, the rule of TD7's
/// policy checkpoints (Fujimoto et al. 2023, "For SALE: State-Action Representation Learning
/// for Deep Reinforcement Learning", section 5), with their schedule.
///
/// The actor is frozen for a round of training episodes (its updates wait for the round's
/// end). A round ends early, rejected, as soon as one of its episodes returns less than the
/// selected policy's worst episode; a round that completes all its episodes is selected (its
/// worst episode is the new bar). Rounds last one episode until `late_from` env steps, then
/// `episodes`; at that switch the bar is lowered by 10% of its magnitude (TD7's reset weight
/// 0.9, sign-safe), because a round of many episodes has a lower minimum than one episode.
/// The assessment uses the training episodes themselves (with exploration noise), so
/// choosing costs no env step. ROS-free, no allocation.
class PolicySelection {
 public:
  enum class Outcome {
    kContinue,  ///< the round goes on: keep the actor frozen
    kRejected,  ///< the round ended below the bar: run the deferred updates
    kSelected,  ///< the round's actor is the new selected policy; run the deferred updates
  };

  /// \brief `episodes` >= 1 per late round, from env step `late_from` on. Throws
  /// std::invalid_argument for episodes < 1.
  PolicySelection(int episodes, long late_from);

  /// \brief Records a finished training episode of the frozen actor (its return) at `env_steps`.
  Outcome endEpisode(double episode_return, long env_steps);

  /// \brief The worst episode return of the selected policy's round (-inf before the first).
  double bar() const { return bar_; }
  /// \brief Episodes per round now (1 before `late_from`).
  int roundEpisodes() const { return round_episodes_; }
  /// \brief Episodes of the current round so far.
  int episodesInRound() const { return episodes_in_round_; }

  /// \brief The round's state (for an exact resume); load throws std::runtime_error on a
  /// truncated or implausible dump.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  int episodes_;
  long late_from_;
  int round_episodes_ = 1;
  int episodes_in_round_ = 0;
  double round_min_ = std::numeric_limits<double>::infinity();
  double bar_ = -std::numeric_limits<double>::infinity();
};

}  // namespace agsp::learner
