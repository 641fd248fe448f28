#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "agsp_sim/ant_env.h"

namespace agsp::sim {

/// \brief Settings of the sim's stepping protocol (the sim nodelet reads them from parameters).
struct LockstepConfig {
  int legs = 4;                      ///< N; commands are (hip, knee) per leg
  bool lockstep = true;              ///< false: free-running (step on every tick())
  double command_timeout = 0.5;      ///< s: lock-step wait per step; free: a command's lifetime
  int learner_lag = 0;               ///< max unacknowledged transitions (0: ignore the learner)
  double ack_timeout = 10.0;         ///< s without an acknowledgement before going on anyway
  bool wait_for_prediction = false;  ///< lock-step: also wait for the predicted dV of each state
  int max_episodes = 0;              ///< stop after this many episodes (0: never)
  std::uint64_t seed = 0;            ///< episode e resets with episodeSeed(seed, e)
  double dt = 0.05;                  ///< s of sim time per step (state stamps)
  /// Failed legs: from step disabled_from_step of every episode their motors give no torque,
  /// whatever their controllers send (or whether they run at all); nothing waits for them.
  std::vector<int> disabled_legs;
  int disabled_from_step = 0;
};

/// \brief Whether `disabled` is a valid LockstepConfig::disabled_legs for `legs` legs: distinct
/// indices in [0, legs), not every leg.
bool validDisabledLegs(const std::vector<int>& disabled, int legs);

/// \brief A state as the sim publishes it.
struct PublishedState {
  AntState state;
  std::uint32_t episode = 0;
  std::vector<double> last_action;          ///< 2N action that led to it; zeros after a reset
  double stamp = 0.0;                       ///< sim time [s], strictly increasing over all states
  std::array<double, 3> step_prediction{};  ///< predicted dV the step into it used (0 after reset)
  std::array<double, 3> step_true_dv{};     ///< that step's v(this) - v(previous) (0 after reset)
};

/// \brief One step of the env, complete once the prediction at its next state is known.
struct PendingTransition {
  std::uint64_t seq = 0;  ///< transitions published before this one
  PublishedState state, next_state;
  std::vector<double> action;                 ///< 2N, in [-1, 1]
  std::array<double, 3> predicted_dv{};       ///< prediction the modules saw at state
  std::array<double, 3> next_predicted_dv{};  ///< at next_state; zeros after a terminal step
  std::array<double, 3> true_dv{};            ///< next_state - state linear velocity
  StepResult result;  ///< reward terms and flags; truncated also when a reset cut the episode
};

/// \brief How an episode ended.
enum class EpisodeEnd { kTruncated, kBelow, kAbove, kNonFinite, kReset, kStepFailed };
/// \brief "truncated", "torso below the healthy range", ...
const char* toString(EpisodeEnd end);

/// \brief Something the shell should log (it chooses level and throttling).
struct LockstepEvent {
  enum class Kind {
    kWaitingForControllers,  ///< the first state was re-sent: not every leg has answered yet
    kMissingCommands,        ///< a step went ahead with zero torque for `count` legs
    kLearnerAckTimeout,      ///< no acknowledgement for ack_timeout: going on
    kBadLeg,                 ///< a command for a leg the sim does not have (`leg`)
    kNonFiniteCommand,       ///< taken as zero torque
    kStepFailed,             ///< `what`: the env threw; a new episode starts
    kEpisodeEnded,           ///< `episode`, `length`, `episode_return`, `end`
    kStopped,                ///< max_episodes reached
    kLegSilent,              ///< free mode: `leg` stopped commanding (zero torque)
    kLegBack,                ///< free mode: `leg` commands again
  };
  Kind kind;
  int leg = -1;
  std::uint32_t episode = 0;
  std::uint32_t step = 0;
  int count = 0;
  int length = 0;
  double episode_return = 0.0;
  EpisodeEnd end = EpisodeEnd::kTruncated;
  const char* what = "";
};

/// \brief What the protocol needs from its host: the env, publishing, logging.
class LockstepShell {
 public:
  virtual ~LockstepShell() = default;
  /// \brief Resets the env with `seed`; returns its first state.
  virtual const AntState& resetEnv(std::uint64_t seed) = 0;
  /// \brief Steps the env with the 2N action; may throw std::exception.
  virtual const AntState& stepEnv(const std::vector<double>& action, StepResult* result) = 0;
  /// \brief A state opened for commands; `resend`: the same state again (still unanswered).
  virtual void publishState(const PublishedState& state, bool resend) = 0;
  virtual void publishTransition(const PendingTransition& transition) = 0;
  virtual void report(const LockstepEvent& event) = 0;
};

/// \brief Counters since start (for diagnostics).
struct LockstepStats {
  std::uint64_t steps = 0;
  std::uint64_t zero_torque_commands = 0;  ///< leg-steps without a command
  std::uint64_t zero_torque_steps = 0;     ///< steps with at least one
  std::uint64_t rejected_commands = 0;     ///< bad leg index or non-finite
  std::uint64_t ack_timeouts = 0;
  std::uint64_t transitions_published = 0;
};

/// \brief Verdict on one leg command.
enum class CommandVerdict {
  kAccepted,
  kNotStarted,    ///< no state published yet
  kBadLeg,        ///< leg index out of range (counted as rejected)
  kNonFinite,     ///< counted as rejected; it answers its step with zero torque
  kWrongEpisode,  ///< an answer to another episode's state (e.g. step 0 before a reset)
  kWrongStep,     ///< an answer to an older (or unknown) step
  kDuplicate,     ///< the leg already answered this step: the first answer counts
  kDisabled,      ///< the leg is disabled at this step (LockstepConfig::disabled_legs): ignored
};

/// \brief The sim's stepping protocol without ROS: which state to publish, when to step with
/// which action, which transition to send.
///
/// Lock-step: a state opens a step; the step runs once every leg has answered it (its episode and
/// step) or command_timeout has passed (missing legs get zero torque), and -- with
/// wait_for_prediction -- its predicted dV has arrived (or the timeout passed), and -- with
/// learner_lag > 0 -- fewer than learner_lag transitions are unacknowledged (or ack_timeout
/// passed). Until every leg has answered once, an unanswered first state is re-sent instead of
/// timing out. A transition is sent when the next state's prediction is known, i.e. just before
/// the next step; a truncated episode's last state waits for its prediction only; a terminal
/// one is sent at once. Free: each tick() steps with each leg's latest command (zero when
/// older than command_timeout). Times are seconds on one monotonic clock. Not thread-safe.
/// Per-step calls do not allocate once the first episode has run.
class LockstepProtocol {
 public:
  /// \brief Throws std::invalid_argument on legs < 1, a timeout <= 0, dt <= 0, or disabled
  /// legs that repeat, lie outside [0, legs) or are all of them.
  LockstepProtocol(const LockstepConfig& config, LockstepShell* shell);

  /// \brief Periodic: starts the first episode once the peers it waits for are connected
  /// (lock-step: controllers; learner_lag > 0: the learner), then checks timeouts (lock-step)
  /// or steps (free).
  void tick(double now, bool controllers_connected, bool learner_connected);
  /// \brief A leg's (hip, knee) answer to state (episode, step); values are clamped to [-1, 1].
  CommandVerdict command(int leg, std::uint32_t episode, std::uint32_t step, double hip,
                         double knee, double now);
  /// \brief The predicted dV of state (episode, step); false when it is not the open state's or
  /// not finite.
  bool prediction(std::uint32_t episode, std::uint32_t step, const std::array<double, 3>& dv,
                  double now);
  /// \brief The learner consumed transitions up to `seq`.
  void acknowledged(std::uint64_t seq, double now);
  /// \brief Ends the episode (its last transition is sent as truncated) and starts the next one,
  /// with `seed` when not null; false after the last episode (max_episodes).
  bool reset(const std::uint64_t* seed, double now);

  bool started() const { return started_; }
  bool stopped() const { return stopped_; }
  /// \brief No state yet, or (lock-step) not every leg has answered once.
  bool waitingForControllers() const { return !started_ || (config_.lockstep && !all_seen_); }
  /// \brief The state last published (valid once started()).
  const PublishedState& current() const { return current_; }
  /// \brief Index of the running episode (episodes finished so far, from the first episode).
  std::uint32_t episode() const { return episode_; }
  /// \brief Before the first state: the episodes start at index `first` (their seeds
  /// episodeSeed(seed, e) with it), e.g. a resumed training's episode count, so a resumed run
  /// meets new initial states instead of repeating its first episodes. max_episodes still counts
  /// this run's own. Ignored once started.
  void setFirstEpisode(std::uint32_t first) {
    if (!started_) episode_ = first_episode_ = first;
  }
  /// \brief The predicted dV the last step used (zeros before the first step of an episode).
  const std::array<double, 3>& lastStepPrediction() const { return current_.step_prediction; }
  const LockstepStats& stats() const { return stats_; }
  const LockstepConfig& config() const { return config_; }
  /// \brief Legs without an answer to the open step, e.g. "1, 3" (allocates: log lines only).
  std::string missingLegs() const;

 private:
  void startEpisode(const std::uint64_t* seed, double now);
  void openState(double now);
  void tryStep(double now);
  void clearAnswers();
  void freeStep(double now);
  void doStep(const std::vector<double>& action, double now);
  void publishPending();
  void endEpisode(EpisodeEnd end, double now);
  void reportEnd(EpisodeEnd end);
  void countZeroTorque(int legs);
  bool timedOut(double now) const { return now - opened_ >= config_.command_timeout; }
  bool complete() const { return received_ == config_.legs; }
  bool disabledNow(int leg) const {
    return disabled_[static_cast<std::size_t>(leg)] &&
           current_.state.step >= config_.disabled_from_step;
  }
  double simTime() const;

  LockstepConfig config_;
  LockstepShell* shell_;
  LockstepStats stats_;
  bool started_ = false, stopped_ = false;
  bool all_seen_ = false;    // every leg has answered once
  bool final_wait_ = false;  // a truncated episode's last state awaits its prediction
  bool warned_step_ = false;
  std::uint32_t episode_ = 0, first_episode_ = 0;
  long reset_ticks_ = 0;     // clock ticks of resets that followed a published state directly
  double last_stamp_ = 0.0;  // of the last published state (sim time starts at 1 s)
  double episode_return_ = 0.0;
  int episode_length_ = 0;
  // Commands of the open step (lock-step).
  double opened_ = 0.0;
  int received_ = 0;
  std::vector<char> have_;
  std::vector<double> action_;
  // Latest command of each leg (free mode).
  std::vector<double> latest_, latest_time_, free_action_;
  std::vector<char> commanded_, silent_;
  std::vector<char> disabled_;  // per leg: in config_.disabled_legs
  // Prediction of the open state.
  std::array<double, 3> dv_{};
  bool have_dv_ = false;
  // Learner back-pressure.
  std::uint64_t acked_ = 0;
  double last_ack_ = 0.0;
  PublishedState current_;
  PendingTransition pending_;
  bool have_pending_ = false;
  EpisodeEnd pending_end_ = EpisodeEnd::kTruncated;  // of the final wait
};

}  // namespace agsp::sim
