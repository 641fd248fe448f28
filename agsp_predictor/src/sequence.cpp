#include "agsp_predictor/sequence.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <iterator>
#include <ostream>
#include <stdexcept>
#include <string>

#include "agsp_msgs/binary_io.h"

namespace agsp::predictor {

TokenHistory::TokenHistory(int seq_len, int token_dim)
    : seq_len_(seq_len), token_dim_(token_dim), window_(static_cast<std::size_t>(seq_len) * token_dim, 0.0f) {
  if (seq_len < 1 || token_dim < 1) throw std::invalid_argument("TokenHistory: seq_len and token_dim must be >= 1");
}

void TokenHistory::reset() {
  std::fill(window_.begin(), window_.end(), 0.0f);
  filled_ = 0;
}

void TokenHistory::push(const float* token) {
  // Shift one token towards the front (oldest first) and append.
  std::memmove(window_.data(), window_.data() + token_dim_, sizeof(float) * (seq_len_ - 1) * token_dim_);
  std::memcpy(window_.data() + static_cast<std::size_t>(seq_len_ - 1) * token_dim_, token, sizeof(float) * token_dim_);
  filled_ = std::min(filled_ + 1, seq_len_);
}

void TokenHistory::replaceNewest(const float* token) {
  if (filled_ == 0) throw std::logic_error("TokenHistory::replaceNewest: no token yet");
  std::memcpy(window_.data() + static_cast<std::size_t>(seq_len_ - 1) * token_dim_, token,
              sizeof(float) * token_dim_);
}

void TokenHistory::restore(const std::vector<float>& window, int filled) {
  if (window.size() != window_.size() || filled < 0 || filled > seq_len_) {
    throw std::invalid_argument("TokenHistory::restore: window of another size");
  }
  window_ = window;
  filled_ = filled;
}

SequenceBuffer::SequenceBuffer(std::int64_t capacity, int seq_len, int token_dim)
    : capacity_(capacity), window_size_(seq_len * token_dim) {
  if (capacity < 1 || seq_len < 1 || token_dim < 1) throw std::invalid_argument("SequenceBuffer: sizes must be >= 1");
  windows_.assign(capacity * window_size_, 0.0f);
  targets_.assign(capacity * 3, 0.0f);
}

void SequenceBuffer::add(const float* window, const float* target) {
  std::memcpy(&windows_[next_ * window_size_], window, sizeof(float) * window_size_);
  std::memcpy(&targets_[next_ * 3], target, sizeof(float) * 3);
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void SequenceBuffer::sample(int batch, std::uint64_t* rng_state, float* windows, float* targets) const {
  if (size_ == 0) throw std::logic_error("SequenceBuffer::sample on an empty buffer");
  for (int b = 0; b < batch; ++b) {
    // splitmix64: a tiny generator whose state is one integer (easy to checkpoint)
    std::uint64_t z = (*rng_state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    const std::int64_t i = static_cast<std::int64_t>(z % static_cast<std::uint64_t>(size_));
    std::memcpy(windows + static_cast<std::size_t>(b) * window_size_, &windows_[i * window_size_],
                sizeof(float) * window_size_);
    std::memcpy(targets + 3 * b, &targets_[i * 3], sizeof(float) * 3);
  }
}

std::int64_t SequenceBuffer::rowByAge(std::int64_t age) const {
  if (age < 0 || age >= size_)
    throw std::out_of_range("SequenceBuffer::rowByAge: no pair of that age");
  // The ring's oldest pair sits size_ rows behind the write position.
  return (next_ - size_ + age + capacity_) % capacity_;
}

void SequenceBuffer::save(std::ostream& out) const {
  const std::int64_t head[4] = {capacity_, window_size_, size_, next_};
  binary::putArray(out, head, std::size(head));
  binary::putArray(out, windows_.data(), static_cast<std::size_t>(size_ * window_size_));
  binary::putArray(out, targets_.data(), static_cast<std::size_t>(size_ * 3));
}

void SequenceBuffer::load(std::istream& in) {
  std::int64_t head[4];
  binary::getArray(in, head, std::size(head));
  // head[3] is the ring's write position: out of range it would send the next add past the buffer.
  if (!in || head[0] != capacity_ || head[1] != window_size_ || head[2] < 0 ||
      head[2] > capacity_ || head[3] < 0 || head[3] >= capacity_ ||
      (head[2] < capacity_ && head[3] != head[2])) {
    throw std::runtime_error("sequence buffer data has other dimensions or is corrupt");
  }
  size_ = head[2];
  next_ = head[3];
  binary::getArray(in, windows_.data(), static_cast<std::size_t>(size_ * window_size_));
  binary::getArray(in, targets_.data(), static_cast<std::size_t>(size_ * 3));
  if (!in) throw std::runtime_error("sequence buffer data is truncated");
}

RunningStats::RunningStats(int dim) : mean_(dim, 0.0), m2_(dim, 0.0) {}

void RunningStats::add(const float* x) {
  // One NaN would stay in the mean for good and make every later normalized input NaN.
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    if (!std::isfinite(x[i]))
      throw std::invalid_argument("RunningStats::add: value " + std::to_string(i) +
                                  " is not finite");
  }
  ++count_;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    const double d = x[i] - mean_[i];
    mean_[i] += d / count_;
    m2_[i] += d * (x[i] - mean_[i]);
  }
}

std::vector<float> RunningStats::mean() const { return std::vector<float>(mean_.begin(), mean_.end()); }

std::vector<float> RunningStats::stddev(double min_std) const {
  std::vector<float> s(mean_.size(), 1.0f);
  if (count_ < 2) return s;
  for (std::size_t i = 0; i < mean_.size(); ++i) s[i] = static_cast<float>(std::max(min_std, std::sqrt(m2_[i] / count_)));
  return s;
}

void RunningStats::save(std::ostream& out) const {
  const std::int64_t head[2] = {count_, static_cast<std::int64_t>(mean_.size())};
  binary::putArray(out, head, std::size(head));
  binary::putArray(out, mean_.data(), static_cast<std::size_t>(mean_.size()));
  binary::putArray(out, m2_.data(), static_cast<std::size_t>(m2_.size()));
}

void RunningStats::load(std::istream& in) {
  std::int64_t head[2];
  binary::getArray(in, head, std::size(head));
  if (!in || head[1] != static_cast<std::int64_t>(mean_.size())) throw std::runtime_error("running stats: wrong size");
  count_ = head[0];
  binary::getArray(in, mean_.data(), static_cast<std::size_t>(mean_.size()));
  binary::getArray(in, m2_.data(), static_cast<std::size_t>(m2_.size()));
  if (!in) throw std::runtime_error("running stats: truncated");
}

}  // namespace agsp::predictor
