#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace agsp::leg_controller {

/// \brief The timing rules of a leg controller, without ROS: which state waits for its
/// prediction, when that wait is over (act with zero dV), and when no state came for too long
/// (the watchdog: zero torque). Times are seconds of a monotonic clock passed in by the caller
/// (LegControllerNodelet passes ros::SteadyTime, the tests plain numbers); `Ptr` is the caller's
/// pointer to a state. Not thread-safe: the nodelet calls it from its one callback queue.
template <typename Ptr>
class CommandTiming {
 public:
  /// \brief What a timer tick asks for.
  struct Tick {
    bool prediction_late = false;  ///< act on pending() with zero dV now
    bool watchdog = false;         ///< no state for watchdog_timeout: zero torque
    bool tripped_now = false;      ///< the first watchdog tick of this silence
  };

  /// \brief Throws std::invalid_argument unless both timeouts are finite and > 0 and, with
  /// use_prediction, prediction_timeout < watchdog_timeout (a waiting state must be answered
  /// before the watchdog calls it stale). `now` starts the watchdog.
  CommandTiming(double prediction_timeout, double watchdog_timeout, bool use_prediction, double now)
      : prediction_timeout_(prediction_timeout),
        watchdog_timeout_(watchdog_timeout),
        last_state_(now) {
    const auto ok = [](double v) { return std::isfinite(v) && v > 0; };
    if (!ok(prediction_timeout) || !ok(watchdog_timeout))
      throw std::invalid_argument("CommandTiming: timeouts must be finite seconds > 0");
    if (use_prediction && !(prediction_timeout < watchdog_timeout))
      throw std::invalid_argument(
          "CommandTiming: prediction_timeout " + std::to_string(prediction_timeout) +
          " must be below watchdog_timeout " + std::to_string(watchdog_timeout));
  }

  /// \brief A state arrived (valid or not): the watchdog starts again.
  void heard(double now) {
    last_state_ = now;
    tripped_ = false;
  }
  /// \brief A valid state waits for its prediction. A newer one replaces a state still waiting
  /// (that one is stale), but the wait runs from the first unanswered state, so states faster
  /// than prediction_timeout with a silent predictor still get answers.
  void wait(Ptr state, double now) {
    if (!pending_) pending_since_ = now;
    pending_ = std::move(state);
  }
  /// \brief The state waiting for its prediction (null if none).
  const Ptr& pending() const { return pending_; }
  /// \brief The waiting state was answered, or must never be (a rejected state came after it).
  void drop() { pending_ = Ptr(); }
  /// \brief For a prediction arriving at `now`: drops the waiting state if no state came for
  /// watchdog_timeout (a starved queue), so not even its own prediction answers it that late.
  /// Returns true if it dropped one.
  bool dropIfStale(double now) {
    if (!pending_ || !silent(now)) return false;
    drop();
    return true;
  }
  /// \brief The timer. The watchdog comes first: a state older than watchdog_timeout is dropped,
  /// never answered late.
  Tick tick(double now) {
    Tick t;
    if (silent(now)) {
      t.watchdog = true;
      t.tripped_now = !tripped_;
      tripped_ = true;
      drop();
    } else if (pending_ && now - pending_since_ > prediction_timeout_) {
      t.prediction_late = true;
    }
    return t;
  }
  bool tripped() const { return tripped_; }

 private:
  bool silent(double now) const { return now - last_state_ > watchdog_timeout_; }

  double prediction_timeout_, watchdog_timeout_;
  double last_state_ = 0.0, pending_since_ = 0.0;
  bool tripped_ = false;
  Ptr pending_;
};

}  // namespace agsp::leg_controller
