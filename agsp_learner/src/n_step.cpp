#include "agsp_learner/n_step.h"

#include <algorithm>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "agsp_msgs/binary_io.h"

namespace agsp::learner {

NStepQueue::NStepQueue(int n, double gamma, int rows, int obs_dim, int act_dim)
    : n_(n), rows_(rows), obs_dim_(obs_dim), act_dim_(act_dim), gamma_(gamma) {
  if (n < 1 || rows < 1 || obs_dim < 1 || act_dim < 1)
    throw std::invalid_argument("NStepQueue: n, rows and dimensions must be positive");
  obs_.assign(static_cast<std::size_t>(n) * rows * obs_dim, 0.0f);
  act_.assign(static_cast<std::size_t>(n) * rows * act_dim, 0.0f);
  reward_.assign(static_cast<std::size_t>(n), 0.0);
  last_next_obs_.assign(static_cast<std::size_t>(rows) * obs_dim, 0.0f);
}

void NStepQueue::emitOldest(bool terminal, ReplayBuffer& out) {
  // Summed in double from the newest end, cast once: with n = 1 the stored reward is exactly
  // the 1-step float(r).
  double ret = 0.0;
  for (int k = count_ - 1; k >= 0; --k) ret = reward_[slot(k)] + gamma_ * ret;
  double weight = 0.0;
  if (!terminal) {
    weight = 1.0;
    for (int k = 1; k < count_; ++k) weight *= gamma_;
  }
  out.addRowsBootstrapped(rows_, obsAt(0), actAt(0), static_cast<float>(ret), last_next_obs_.data(),
                          static_cast<float>(weight));
  head_ = (head_ + 1) % n_;
  --count_;
}

void NStepQueue::push(const float* obs, const float* act, double reward, const float* next_obs,
                      bool terminal, bool truncated, ReplayBuffer& out) {
  const std::size_t no = static_cast<std::size_t>(rows_) * obs_dim_;
  const std::size_t na = static_cast<std::size_t>(rows_) * act_dim_;
  const std::size_t s = slot(count_);  // count_ < n_: a full queue emitted its oldest already
  std::copy(obs, obs + no, obs_.begin() + s * no);
  std::copy(act, act + na, act_.begin() + s * na);
  reward_[s] = reward;
  ++count_;
  std::copy(next_obs, next_obs + no, last_next_obs_.begin());
  if (terminal || truncated) {
    while (count_ > 0) emitOldest(terminal, out);
  } else if (count_ == n_) {
    emitOldest(false, out);
  }
}

void NStepQueue::flush(ReplayBuffer& out) {
  while (count_ > 0) emitOldest(false, out);
}

namespace {
constexpr std::uint32_t kMagic = 0x4147534e;  // "AGSN"

}  // namespace

void NStepQueue::save(std::ostream& out) const {
  binary::put(out, kMagic);
  const std::int32_t head[5] = {n_, rows_, obs_dim_, act_dim_, count_};
  binary::putArray(out, head, 5);
  binary::putArray(out, last_next_obs_.data(), last_next_obs_.size());
  for (int k = 0; k < count_; ++k) {  // oldest first
    binary::putArray(out, obsAt(k), static_cast<std::size_t>(rows_) * obs_dim_);
    binary::putArray(out, actAt(k), static_cast<std::size_t>(rows_) * act_dim_);
    binary::put(out, reward_[slot(k)]);
  }
}

void NStepQueue::load(std::istream& in) {
  std::uint32_t magic = 0;
  binary::get(in, magic);
  std::int32_t head[5] = {0, 0, 0, 0, 0};
  binary::getArray(in, head, 5);
  if (!in || magic != kMagic) throw std::runtime_error("n-step queue data is corrupt (bad header)");
  if (head[0] != n_ || head[1] != rows_ || head[2] != obs_dim_ || head[3] != act_dim_ ||
      head[4] < 0 || head[4] >= n_)
    throw std::runtime_error("n-step queue data has another shape (n " + std::to_string(head[0]) +
                             ", " + std::to_string(head[4]) + " pending steps)");
  binary::getArray(in, last_next_obs_.data(), last_next_obs_.size());
  head_ = 0;  // loaded oldest first into slots 0..count-1
  count_ = head[4];
  const std::size_t no = static_cast<std::size_t>(rows_) * obs_dim_;
  const std::size_t na = static_cast<std::size_t>(rows_) * act_dim_;
  for (int k = 0; k < count_; ++k) {
    binary::getArray(in, &obs_[k * no], no);
    binary::getArray(in, &act_[k * na], na);
    binary::get(in, reward_[k]);
  }
  if (!in) {
    count_ = 0;
    throw std::runtime_error("n-step queue data is truncated");
  }
}

}  // namespace agsp::learner
