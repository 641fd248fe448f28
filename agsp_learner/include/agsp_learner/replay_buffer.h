#pragma once

#include <cstdint>
#include <iosfwd>
#include <random>
#include <vector>

namespace agsp::learner {

/// \brief Preallocated ring buffer of transitions (o, a, r, o', not_done), float32.
///
/// not_done multiplies the discounted target value of o' (TD3's target is r + gamma * w * Q'):
/// 1, or 0 when the transition ended in a termination (a truncation still bootstraps).
///
/// A-CTDE pools every module's transition of every step here: addRows() takes the N per-leg
/// rows of one env step at once. Sampling is uniform over the stored rows, with replacement.
/// Each row records its step (a running number, the step's leg count and the row's leg), so a
/// joint sample of a mix of bodies takes the legs of its own step (sampleJointMixed).
class ReplayBuffer {
 public:
  /// \brief Allocates capacity rows up front; throws std::invalid_argument on non-positive sizes.
  ReplayBuffer(std::int64_t capacity, int obs_dim, int act_dim);

  /// \brief Adds `rows` transitions; obs/next_obs are rows x obs_dim, act rows x act_dim.
  /// All rows share the step's reward and terminal flag (the shared A-CTDE reward).
  void addRows(int rows, const float* obs, const float* act, float reward, const float* next_obs,
               bool terminal);

  /// \brief Writes `batch` uniformly drawn rows into the preallocated output arrays.
  void sample(int batch, std::mt19937_64& rng, float* obs, float* act, float* reward,
              float* next_obs, float* not_done) const;

  /// \brief For a critic that sees other legs: rows are stored `legs` per env step (addRows with
  /// rows == legs, capacity a multiple of legs). Draws a step and a leg i uniformly and writes
  /// i's obs, the actions of legs i + offsets[k] (mod legs) in that order (batch x
  /// K*act_dim, K = offsets.size(); offsets 0, 1, ..., legs-1: own first, then i+1, ...),
  /// reward, not_done, and those legs' next obs in the same order (batch*K x obs_dim).
  void sampleJoint(int batch, int legs, const std::vector<int>& offsets, std::mt19937_64& rng,
                   float* obs, float* joint_act, float* reward, float* next_obs_all,
                   float* not_done) const;

  /// \brief sampleJoint for a buffer of steps with different leg counts (training on a mix of
  /// bodies): draws a stored row uniformly among those whose step is still whole (the ring may
  /// have overwritten the first rows of the oldest one) and takes its step's legs from the
  /// rows' own record; offsets are taken modulo that step's leg count. Throws
  /// std::logic_error on a buffer loaded from a dump without that record.
  void sampleJointMixed(int batch, const std::vector<int>& offsets, std::mt19937_64& rng,
                        float* obs, float* joint_act, float* reward, float* next_obs_all,
                        float* not_done) const;

  std::int64_t size() const { return size_; }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t next() const { return next_; }  ///< slot the next row goes to
  int obsDim() const { return obs_dim_; }
  int actDim() const { return act_dim_; }
  /// \brief Row i (0 <= i < size) for tests and inspection.
  const float* obsRow(std::int64_t i) const { return &obs_[i * obs_dim_]; }
  const float* actRow(std::int64_t i) const { return &act_[i * act_dim_]; }
  float reward(std::int64_t i) const { return reward_[i]; }
  float notDone(std::int64_t i) const { return not_done_[i]; }
  /// \brief Row i's step: its leg count (0: unknown, a dump from before the record) and index.
  int stepLegs(std::int64_t i) const { return step_legs_[i]; }
  int legInStep(std::int64_t i) const { return leg_[i]; }

  /// \brief Binary dump of the stored rows (only size() rows are written).
  void save(std::ostream& out) const;
  /// \brief Loads a dump of a buffer with the same dimensions (one from before the step record
  /// loads with unknown steps; the cost column of the removed ceiling cost is skipped); throws
  /// std::runtime_error otherwise.
  void load(std::istream& in);

 private:
  // A step's rows are consecutive modulo the ring (a mix of bodies may straddle its end).
  std::int64_t ringRow(std::int64_t r) const { return ((r % capacity_) + capacity_) % capacity_; }
  // One joint sample b: row `leg` of the step starting at row `base`.
  void copyJoint(int b, std::int64_t base, int leg, int legs, const std::vector<int>& offsets,
                 float* obs, float* joint_act, float* reward, float* next_obs_all,
                 float* not_done) const;

  std::int64_t capacity_;
  int obs_dim_, act_dim_;
  std::vector<float> obs_, act_, reward_, next_obs_, not_done_;
  // Each row's step: a running step number (whole-step check), its leg count and the row's leg.
  std::vector<std::int64_t> step_;
  std::vector<std::int16_t> step_legs_, leg_;
  std::int64_t size_ = 0, next_ = 0, steps_added_ = 0;
};

}  // namespace agsp::learner
