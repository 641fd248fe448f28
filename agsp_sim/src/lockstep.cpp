#include "agsp_sim/lockstep.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>

namespace agsp::sim {

const char* toString(EpisodeEnd end) {
  switch (end) {
    case EpisodeEnd::kTruncated:
      return "truncated (time limit)";
    case EpisodeEnd::kBelow:
      return "terminated: torso below the healthy range";
    case EpisodeEnd::kAbove:
      return "terminated: torso above the healthy range";
    case EpisodeEnd::kNonFinite:
      return "terminated: non-finite state";
    case EpisodeEnd::kReset:
      return "reset by the reset service";
    case EpisodeEnd::kStepFailed:
      return "the step failed";
  }
  return "?";
}

bool validDisabledLegs(const std::vector<int>& disabled, int legs) {
  std::vector<char> seen(static_cast<std::size_t>(std::max(legs, 0)), 0);
  for (int leg : disabled) {
    if (leg < 0 || leg >= legs || seen[static_cast<std::size_t>(leg)]) return false;
    seen[static_cast<std::size_t>(leg)] = 1;
  }
  return static_cast<int>(disabled.size()) < legs;
}

LockstepProtocol::LockstepProtocol(const LockstepConfig& config, LockstepShell* shell)
    : config_(config), shell_(shell) {
  if (config.legs < 1) throw std::invalid_argument("LockstepProtocol: legs must be >= 1");
  if (!(config.command_timeout > 0.0))
    throw std::invalid_argument("LockstepProtocol: command_timeout must be > 0 s");
  if (!(config.ack_timeout > 0.0))
    throw std::invalid_argument("LockstepProtocol: ack_timeout must be > 0 s");
  if (!(config.dt > 0.0)) throw std::invalid_argument("LockstepProtocol: dt must be > 0 s");
  if (config.learner_lag < 0 || config.max_episodes < 0)
    throw std::invalid_argument("LockstepProtocol: learner_lag and max_episodes must be >= 0");
  if (!shell) throw std::invalid_argument("LockstepProtocol: no shell");
  const std::size_t n = static_cast<std::size_t>(config.legs);
  if (!validDisabledLegs(config.disabled_legs, config.legs))
    throw std::invalid_argument("LockstepProtocol: disabled_legs must be distinct legs in [0, " +
                                std::to_string(config.legs) + "), not every leg");
  disabled_.assign(n, 0);
  for (int leg : config.disabled_legs) disabled_[static_cast<std::size_t>(leg)] = 1;
  if (config.disabled_from_step < 0)
    throw std::invalid_argument("LockstepProtocol: disabled_from_step must be >= 0");
  have_.assign(n, 0);
  action_.assign(2 * n, 0.0);
  latest_.assign(2 * n, 0.0);
  latest_time_.assign(n, -1e300);
  free_action_.assign(2 * n, 0.0);
  commanded_.assign(n, 0);
  silent_.assign(n, 0);
  current_.last_action.assign(2 * n, 0.0);
  pending_.action.assign(2 * n, 0.0);
}

double LockstepProtocol::simTime() const {
  return 1.0 + static_cast<double>(static_cast<long>(stats_.steps) + reset_ticks_) * config_.dt;
}

std::string LockstepProtocol::missingLegs() const {
  std::string s;
  for (int i = 0; i < config_.legs; ++i) {
    if (!have_[i]) s += (s.empty() ? "" : ", ") + std::to_string(i);
  }
  return s;
}

void LockstepProtocol::tick(double now, bool controllers_connected, bool learner_connected) {
  if (stopped_) return;
  if (!started_) {
    // Lock-step training waits for the controllers (and the learner) before the first state.
    if (config_.lockstep && !controllers_connected) return;
    if (config_.learner_lag > 0 && !learner_connected) return;
    last_ack_ = now;
    startEpisode(nullptr, now);
    return;
  }
  if (config_.lockstep) {
    tryStep(now);
  } else {
    freeStep(now);
  }
}

CommandVerdict LockstepProtocol::command(int leg, std::uint32_t episode, std::uint32_t step,
                                         double hip, double knee, double now) {
  if (!started_) return CommandVerdict::kNotStarted;
  if (leg < 0 || leg >= config_.legs) {
    ++stats_.rejected_commands;
    LockstepEvent e{LockstepEvent::Kind::kBadLeg};
    e.leg = leg;
    shell_->report(e);
    return CommandVerdict::kBadLeg;
  }
  bool finite = std::isfinite(hip) && std::isfinite(knee);
  if (!finite) {
    // Zero torque from now on, not the leg's previous command until command_timeout.
    ++stats_.rejected_commands;
    LockstepEvent e{LockstepEvent::Kind::kNonFiniteCommand};
    e.leg = leg;
    shell_->report(e);
    hip = knee = 0.0;
  }
  if (disabledNow(leg)) return CommandVerdict::kDisabled;  // its motors are dead: no torque
  hip = std::clamp(hip, -1.0, 1.0);
  knee = std::clamp(knee, -1.0, 1.0);
  latest_[2 * leg] = hip;
  latest_[2 * leg + 1] = knee;
  latest_time_[leg] = now;
  commanded_[leg] = 1;
  if (silent_[leg]) {
    silent_[leg] = 0;
    LockstepEvent e{LockstepEvent::Kind::kLegBack};
    e.leg = leg;
    shell_->report(e);
  }
  const CommandVerdict ok = finite ? CommandVerdict::kAccepted : CommandVerdict::kNonFinite;
  if (!config_.lockstep) return ok;
  if (episode != current_.episode) return CommandVerdict::kWrongEpisode;
  if (step != static_cast<std::uint32_t>(current_.state.step)) return CommandVerdict::kWrongStep;
  if (have_[leg]) return CommandVerdict::kDuplicate;
  have_[leg] = 1;
  ++received_;
  action_[2 * leg] = hip;
  action_[2 * leg + 1] = knee;
  tryStep(now);
  return ok;
}

bool LockstepProtocol::prediction(std::uint32_t episode, std::uint32_t step,
                                  const std::array<double, 3>& dv, double now) {
  if (!started_ || episode != current_.episode ||
      step != static_cast<std::uint32_t>(current_.state.step))
    return false;
  if (!std::isfinite(dv[0]) || !std::isfinite(dv[1]) || !std::isfinite(dv[2])) return false;
  dv_ = dv;
  have_dv_ = true;
  if (config_.lockstep) tryStep(now);
  return true;
}

void LockstepProtocol::acknowledged(std::uint64_t seq, double now) {
  if (seq + 1 > acked_) acked_ = seq + 1;
  last_ack_ = now;
  if (started_ && config_.lockstep) tryStep(now);
}

bool LockstepProtocol::reset(const std::uint64_t* seed, double now) {
  if (stopped_) return false;
  // The last completed step is a transition (it only waited for the next prediction; a terminal
  // one was sent at once); the episode ends after it, so it is sent as truncated. The step
  // interrupted now never ran.
  if (have_pending_) {
    pending_.result.truncated = true;
    publishPending();
  }
  if (started_) reportEnd(final_wait_ ? pending_end_ : EpisodeEnd::kReset);
  ++episode_;
  startEpisode(seed, now);
  return true;
}

void LockstepProtocol::startEpisode(const std::uint64_t* seed, double now) {
  const AntState& s = shell_->resetEnv(seed ? *seed : episodeSeed(config_.seed, episode_));
  current_.state = s;
  current_.episode = episode_;
  std::fill(current_.last_action.begin(), current_.last_action.end(), 0.0);
  current_.step_prediction = {0, 0, 0};
  current_.step_true_dv = {0, 0, 0};
  // A reset publishes its first state without a physics step: one dt more on the clock, so every
  // stamp increases (tf2 drops a repeated stamp; rviz would show the previous episode's pose).
  if (started_ && simTime() <= last_stamp_) ++reset_ticks_;
  current_.stamp = simTime();
  started_ = true;
  final_wait_ = false;
  episode_return_ = 0.0;
  episode_length_ = 0;
  openState(now);
}

// Publishes current_ and opens its step for commands and its prediction.
void LockstepProtocol::openState(double now) {
  last_stamp_ = current_.stamp;
  opened_ = now;
  clearAnswers();
  dv_ = {0, 0, 0};
  have_dv_ = false;
  shell_->publishState(current_, false);
}

// No answers to the open step yet; a disabled leg counts as answered with zero torque.
void LockstepProtocol::clearAnswers() {
  received_ = 0;
  std::fill(have_.begin(), have_.end(), 0);
  std::fill(action_.begin(), action_.end(), 0.0);
  for (int i = 0; i < config_.legs; ++i) {
    if (disabledNow(i)) {
      have_[static_cast<std::size_t>(i)] = 1;
      ++received_;
    }
  }
}

void LockstepProtocol::tryStep(double now) {
  if (stopped_) return;  // a late command or prediction after the last episode steps nothing
  if (!all_seen_) {
    // Until every controller has answered once (nodelets load one after the other), an
    // unanswered first state is re-sent instead of timing out into zero torque.
    if (!complete()) {
      if (timedOut(now)) {
        shell_->report(LockstepEvent{LockstepEvent::Kind::kWaitingForControllers});
        shell_->publishState(current_, true);
        opened_ = now;
        clearAnswers();
      }
      return;
    }
    all_seen_ = true;
  }
  if (final_wait_) {
    // A truncated episode's last state only waits for its prediction (the learner bootstraps
    // from it, as agsp_train does); the legs' answers to it are never stepped.
    if (!have_dv_ && !timedOut(now)) return;
    final_wait_ = false;
    publishPending();
    endEpisode(pending_end_, now);
    return;
  }
  if (!complete() && !timedOut(now)) return;
  if (config_.wait_for_prediction && !have_dv_ && !timedOut(now)) return;
  if (!complete() && !warned_step_) {
    countZeroTorque(config_.legs - received_);
    LockstepEvent e{LockstepEvent::Kind::kMissingCommands};
    e.episode = current_.episode;
    e.step = static_cast<std::uint32_t>(current_.state.step);
    e.count = config_.legs - received_;
    shell_->report(e);
    warned_step_ = true;
  }
  publishPending();
  if (config_.learner_lag > 0 &&
      stats_.transitions_published - acked_ >= static_cast<std::uint64_t>(config_.learner_lag)) {
    if (now - last_ack_ < config_.ack_timeout) return;  // the learner is behind: wait for its ack
    ++stats_.ack_timeouts;
    shell_->report(LockstepEvent{LockstepEvent::Kind::kLearnerAckTimeout});
    acked_ = stats_.transitions_published;
    last_ack_ = now;
  }
  warned_step_ = false;
  doStep(action_, now);
}

void LockstepProtocol::freeStep(double now) {
  int stale = 0;
  for (int i = 0; i < config_.legs; ++i) {
    if (disabledNow(i)) {
      free_action_[2 * i] = free_action_[2 * i + 1] = 0.0;
    } else if (now - latest_time_[i] > config_.command_timeout) {
      free_action_[2 * i] = free_action_[2 * i + 1] = 0.0;
      ++stale;
      if (commanded_[i] && !silent_[i]) {
        silent_[i] = 1;
        LockstepEvent e{LockstepEvent::Kind::kLegSilent};
        e.leg = i;
        shell_->report(e);
      }
    } else {
      free_action_[2 * i] = latest_[2 * i];
      free_action_[2 * i + 1] = latest_[2 * i + 1];
    }
  }
  countZeroTorque(stale);
  publishPending();
  doStep(free_action_, now);
}

void LockstepProtocol::countZeroTorque(int legs) {
  if (legs <= 0) return;
  stats_.zero_torque_commands += static_cast<std::uint64_t>(legs);
  ++stats_.zero_torque_steps;
}

// The transition of the previous step gets the prediction the modules saw at its next state.
void LockstepProtocol::publishPending() {
  if (!have_pending_) return;
  pending_.next_predicted_dv = dv_;
  pending_.seq = stats_.transitions_published++;
  shell_->publishTransition(pending_);
  have_pending_ = false;
}

void LockstepProtocol::doStep(const std::vector<double>& action, double now) {
  PendingTransition& tr = pending_;
  tr.state = current_;
  tr.action = action;
  tr.predicted_dv = dv_;
  StepResult r;
  try {
    const AntState& next = shell_->stepEnv(action, &r);
    tr.next_state.state = next;
  } catch (const std::exception& ex) {
    LockstepEvent e{LockstepEvent::Kind::kStepFailed};
    e.what = ex.what();
    shell_->report(e);
    reportEnd(EpisodeEnd::kStepFailed);
    ++episode_;
    startEpisode(nullptr, now);
    return;
  }
  ++stats_.steps;
  ++episode_length_;
  episode_return_ += r.reward;
  const auto& v0 = tr.state.state.linear_velocity;
  const auto& v1 = tr.next_state.state.linear_velocity;
  tr.true_dv = {v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]};
  tr.result = r;
  PublishedState& next = tr.next_state;
  next.episode = episode_;
  next.last_action = action;
  next.stamp = simTime();
  next.step_prediction = tr.predicted_dv;
  next.step_true_dv = tr.true_dv;
  have_pending_ = true;
  if (r.terminated || r.truncated) {
    // The env's own classification (AntEnv: StepResult::cause).
    pending_end_ = !r.terminated                          ? EpisodeEnd::kTruncated
                   : r.cause == EndCause::kNonFinite      ? EpisodeEnd::kNonFinite
                   : r.cause == EndCause::kAboveRange     ? EpisodeEnd::kAbove
                                                          : EpisodeEnd::kBelow;
    if (config_.lockstep && config_.wait_for_prediction && !r.terminated) {
      // Bootstrapped: its next observation needs the prediction of that state.
      final_wait_ = true;
      current_ = next;
      openState(now);
      return;
    }
    dv_ = {0, 0, 0};
    publishPending();  // a terminal transition is never bootstrapped: no prediction to wait for
    endEpisode(pending_end_, now);
  } else {
    current_ = next;
    openState(now);
  }
}

void LockstepProtocol::reportEnd(EpisodeEnd end) {
  LockstepEvent e{LockstepEvent::Kind::kEpisodeEnded};
  e.episode = current_.episode;
  e.length = episode_length_;
  e.episode_return = episode_return_;
  e.end = end;
  shell_->report(e);
}

void LockstepProtocol::endEpisode(EpisodeEnd end, double now) {
  reportEnd(end);
  ++episode_;
  if (config_.max_episodes > 0 &&
      episode_ - first_episode_ >= static_cast<std::uint32_t>(config_.max_episodes)) {
    stopped_ = true;
    shell_->report(LockstepEvent{LockstepEvent::Kind::kStopped});
    return;
  }
  startEpisode(nullptr, now);
}

}  // namespace agsp::sim
