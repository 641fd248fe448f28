#pragma once

#include <deque>
#include <utility>

namespace agsp::learner {

/// \brief A rate over the last `window` seconds of a cumulative count (env steps, updates).
///
/// Progress reports average over a recent window, not since the start: a run's fast uniform
/// warm-up would otherwise inflate its steps/s (and shorten its ETA) for a long time.
class RecentRate {
 public:
  explicit RecentRate(double window_s = 60.0) : window_(window_s) {}
  /// \brief The cumulative count at time t [s] (t not decreasing).
  void add(double t, double count) {
    samples_.emplace_back(t, count);
    // Keep one sample at or before the window's start, so the window is always covered.
    while (samples_.size() > 2 && samples_[1].first <= t - window_) samples_.pop_front();
  }
  /// \brief Count per second over the window; 0 before two samples or over no time.
  double rate() const {
    if (samples_.size() < 2) return 0.0;
    const auto& [t0, c0] = samples_.front();
    const auto& [t1, c1] = samples_.back();
    return t1 > t0 ? (c1 - c0) / (t1 - t0) : 0.0;
  }

 private:
  double window_;
  std::deque<std::pair<double, double>> samples_;
};

}  // namespace agsp::learner
