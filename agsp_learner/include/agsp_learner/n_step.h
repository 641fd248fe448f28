#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "agsp_learner/replay_buffer.h"

namespace agsp::learner {

/// \brief Turns one environment's steps into n-step transitions for the replay buffer.
///
/// A step's transition leaves the queue once n steps follow it (reward sum_k gamma^k r_{t+k},
/// the state n steps on, bootstrap weight gamma^(n-1), so the TD3 target's gamma makes it
/// gamma^n), or when its episode ends first: a termination flushes every pending step with
/// weight 0, a truncation (or a gap in an external stream, flush()) with gamma^(m-1) at the
/// last state for the m steps left. With n = 1 every step goes straight to the buffer as a
/// plain 1-step transition (weight 1, or 0 when terminal).
class NStepQueue {
 public:
  /// \brief `rows` rows per step (the modules of one env step), dimensions as the buffer's.
  NStepQueue(int n, double gamma, int rows, int obs_dim, int act_dim);

  /// \brief Adds one step; writes every transition it completes into `out`.
  void push(const float* obs, const float* act, double reward, const float* next_obs, bool terminal,
            bool truncated, ReplayBuffer& out);
  /// \brief Writes every pending step as truncated at the last state seen (the episode's stream
  /// broke off); the queue is empty afterwards.
  void flush(ReplayBuffer& out);

  int pending() const { return count_; }

  /// \brief The pending steps (for an exact resume); load throws std::runtime_error on a dump of
  /// another shape.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  // Pending step k (0 = oldest) lives in ring slot (head_ + k) % n: preallocated, so a step
  // allocates nothing.
  const float* obsAt(int k) const { return &obs_[slot(k) * rows_ * obs_dim_]; }
  const float* actAt(int k) const { return &act_[slot(k) * rows_ * act_dim_]; }
  std::size_t slot(int k) const { return static_cast<std::size_t>((head_ + k) % n_); }
  void emitOldest(bool terminal, ReplayBuffer& out);

  int n_, rows_, obs_dim_, act_dim_;
  double gamma_;
  std::vector<float> obs_, act_, last_next_obs_;
  std::vector<double> reward_;
  int head_ = 0, count_ = 0;
};

}  // namespace agsp::learner
