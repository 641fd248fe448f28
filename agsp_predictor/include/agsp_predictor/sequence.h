#pragma once

#include <cstdint>
#include <iosfwd>
#include <vector>

namespace agsp::predictor {

/// \brief The last `seq_len` tokens of an episode, oldest first, zero-padded at the start.
///
/// A token describes one control step: the body and all joints at that step plus the collective
/// actions of the step before. The prediction made from the window ending at step t is for the
/// change of torso velocity from t to t+1, so it never sees what it predicts (causal).
class TokenHistory {
 public:
  TokenHistory(int seq_len, int token_dim);
  /// \brief Starts an episode: forgets every token.
  void reset();
  /// \brief Appends the token of the current step (token_dim values).
  void push(const float* token);
  /// \brief Overwrites the newest token (after a push: values of the current step that are
  /// known only later in the step). Throws std::logic_error before the first push.
  void replaceNewest(const float* token);
  /// \brief The window, seq_len x token_dim, oldest first; missing steps are zeros.
  const std::vector<float>& window() const { return window_; }
  int seqLen() const { return seq_len_; }
  int tokenDim() const { return token_dim_; }
  int filled() const { return filled_; }
  /// \brief Restores a saved window (checkpoints).
  void restore(const std::vector<float>& window, int filled);

 private:
  int seq_len_, token_dim_, filled_ = 0;
  std::vector<float> window_;
};

/// \brief Ring buffer of (window, target dV) training pairs for the predictor, preallocated.
class SequenceBuffer {
 public:
  SequenceBuffer(std::int64_t capacity, int seq_len, int token_dim);
  /// \brief window: windowSize() values.
  void add(const float* window, const float* target);
  /// \brief `batch` uniform draws into windows (batch x seq_len x token_dim) and targets (batch x 3).
  void sample(int batch, std::uint64_t* rng_state, float* windows, float* targets) const;
  std::int64_t size() const { return size_; }
  std::int64_t capacity() const { return capacity_; }
  int windowSize() const { return window_size_; }
  const float* windowRow(std::int64_t i) const { return &windows_[i * window_size_]; }
  const float* targetRow(std::int64_t i) const { return &targets_[i * 3]; }
  /// \brief The storage row of the `age`-th oldest stored pair (0: the oldest, size() - 1: the
  /// newest), for reading the pairs in the order they were added. Throws std::out_of_range.
  std::int64_t rowByAge(std::int64_t age) const;
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  std::int64_t capacity_;
  int window_size_;
  std::vector<float> windows_, targets_;
  std::int64_t size_ = 0, next_ = 0;
};

/// \brief Running per-feature mean and variance (Welford), used to normalize inputs and targets.
class RunningStats {
 public:
  explicit RunningStats(int dim = 0);
  /// \brief Throws std::invalid_argument (and changes nothing) when a value is not finite.
  void add(const float* x);
  int dim() const { return static_cast<int>(mean_.size()); }
  std::int64_t count() const { return count_; }
  std::vector<float> mean() const;
  /// \brief Standard deviation, floored at `min_std` so constant features do not blow up.
  std::vector<float> stddev(double min_std = 1e-3) const;
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  std::int64_t count_ = 0;
  std::vector<double> mean_, m2_;
};

}  // namespace agsp::predictor
