#include "agsp_learner/replay_buffer.h"

#include <algorithm>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "agsp_msgs/binary_io.h"

namespace agsp::learner {

ReplayBuffer::ReplayBuffer(std::int64_t capacity, int obs_dim, int act_dim)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim) {
  if (capacity <= 0 || obs_dim <= 0 || act_dim <= 0) {
    throw std::invalid_argument("ReplayBuffer: capacity, obs_dim and act_dim must be positive");
  }
  obs_.assign(capacity * obs_dim, 0.0f);
  next_obs_.assign(capacity * obs_dim, 0.0f);
  act_.assign(capacity * act_dim, 0.0f);
  reward_.assign(capacity, 0.0f);
  not_done_.assign(capacity, 0.0f);
  step_.assign(capacity, -1);
  step_legs_.assign(capacity, 0);
  leg_.assign(capacity, 0);
}

void ReplayBuffer::addRows(int rows, const float* obs, const float* act, float reward,
                           const float* next_obs, bool terminal) {
  if (rows <= 0 || rows > capacity_ || rows > 32767)
    throw std::invalid_argument("ReplayBuffer::addRows: rows must be in [1, capacity]");
  for (int r = 0; r < rows; ++r) {
    const std::int64_t i = next_;
    std::memcpy(&obs_[i * obs_dim_], obs + static_cast<std::size_t>(r) * obs_dim_,
                obs_dim_ * sizeof(float));
    std::memcpy(&next_obs_[i * obs_dim_], next_obs + static_cast<std::size_t>(r) * obs_dim_,
                obs_dim_ * sizeof(float));
    std::memcpy(&act_[i * act_dim_], act + static_cast<std::size_t>(r) * act_dim_,
                act_dim_ * sizeof(float));
    reward_[i] = reward;
    not_done_[i] = terminal ? 0.0f : 1.0f;
    step_[i] = steps_added_;
    step_legs_[i] = static_cast<std::int16_t>(rows);
    leg_[i] = static_cast<std::int16_t>(r);
    next_ = (next_ + 1) % capacity_;
    size_ = std::min(size_ + 1, capacity_);
  }
  ++steps_added_;
}

void ReplayBuffer::sample(int batch, std::mt19937_64& rng, float* obs, float* act, float* reward,
                          float* next_obs, float* not_done) const {
  if (size_ == 0) throw std::logic_error("ReplayBuffer::sample on an empty buffer");
  std::uniform_int_distribution<std::int64_t> pick(0, size_ - 1);
  for (int b = 0; b < batch; ++b) {
    const std::int64_t i = pick(rng);
    std::memcpy(obs + static_cast<std::size_t>(b) * obs_dim_, &obs_[i * obs_dim_],
                obs_dim_ * sizeof(float));
    std::memcpy(next_obs + static_cast<std::size_t>(b) * obs_dim_, &next_obs_[i * obs_dim_],
                obs_dim_ * sizeof(float));
    std::memcpy(act + static_cast<std::size_t>(b) * act_dim_, &act_[i * act_dim_],
                act_dim_ * sizeof(float));
    reward[b] = reward_[i];
    not_done[b] = not_done_[i];
  }
}

void ReplayBuffer::sampleJoint(int batch, int legs, const std::vector<int>& offsets,
                               std::mt19937_64& rng, float* obs, float* joint_act, float* reward,
                               float* next_obs_all, float* not_done) const {
  if (size_ < legs || size_ % legs != 0 || capacity_ % legs != 0) {
    throw std::logic_error("ReplayBuffer::sampleJoint needs whole steps of " +
                           std::to_string(legs) + " rows");
  }
  std::uniform_int_distribution<std::int64_t> pick_step(0, size_ / legs - 1);
  std::uniform_int_distribution<int> pick_leg(0, legs - 1);
  for (int b = 0; b < batch; ++b) {
    const std::int64_t base = pick_step(rng) * legs;
    const int leg = pick_leg(rng);
    copyJoint(b, base, leg, legs, offsets, obs, joint_act, reward, next_obs_all, not_done);
  }
}

void ReplayBuffer::copyJoint(int b, std::int64_t base, int leg, int legs,
                             const std::vector<int>& offsets, float* obs, float* joint_act,
                             float* reward, float* next_obs_all, float* not_done) const {
  const int seen = static_cast<int>(offsets.size());
  const std::int64_t i = ringRow(base + leg);
  std::memcpy(obs + static_cast<std::size_t>(b) * obs_dim_, &obs_[i * obs_dim_],
              obs_dim_ * sizeof(float));
  for (int k = 0; k < seen; ++k) {
    const std::int64_t j = ringRow(base + ((leg + offsets[k]) % legs + legs) % legs);
    std::memcpy(joint_act + (static_cast<std::size_t>(b) * seen + k) * act_dim_,
                &act_[j * act_dim_], act_dim_ * sizeof(float));
    std::memcpy(next_obs_all + (static_cast<std::size_t>(b) * seen + k) * obs_dim_,
                &next_obs_[j * obs_dim_], obs_dim_ * sizeof(float));
  }
  reward[b] = reward_[i];
  not_done[b] = not_done_[i];
}

void ReplayBuffer::sampleJointMixed(int batch, const std::vector<int>& offsets,
                                    std::mt19937_64& rng, float* obs, float* joint_act,
                                    float* reward, float* next_obs_all, float* not_done) const {
  if (size_ == 0) throw std::logic_error("ReplayBuffer::sampleJointMixed on an empty buffer");
  std::uniform_int_distribution<std::int64_t> pick(0, size_ - 1);
  for (int b = 0; b < batch; ++b) {
    std::int64_t i = 0, base = 0;
    int legs = 0;
    for (int tries = 0;; ++tries) {  // only the oldest step can be partly overwritten
      i = pick(rng);
      legs = step_legs_[i];
      if (legs == 0)
        throw std::logic_error(
            "ReplayBuffer::sampleJointMixed: the buffer holds rows without their step record "
            "(loaded from an older dump)");
      base = i - leg_[i];
      bool whole = true;
      for (int k = 0; k < legs && whole; ++k) whole = step_[ringRow(base + k)] == step_[i];
      if (whole) break;
      if (tries > 1000) throw std::logic_error("ReplayBuffer::sampleJointMixed: no whole step");
    }
    copyJoint(b, base, leg_[i], legs, offsets, obs, joint_act, reward, next_obs_all, not_done);
  }
}

namespace {
constexpr std::uint32_t kMagic = 0x41475254;  // "AGRT": with the step record
// Older dumps: "AGRR" (no step record), "AGRC" and "AGRS" (a cost column of the removed ceiling
// cost, skipped; AGRS with the step record).
constexpr std::uint32_t kMagicPlain = 0x41475252, kMagicCost = 0x41475243,
                        kMagicCostSteps = 0x41475253;

}  // namespace

void ReplayBuffer::save(std::ostream& out) const {
  const std::int64_t head[5] = {kMagic, capacity_, obs_dim_, act_dim_, size_};
  binary::putArray(out, head, 5);
  binary::put(out, next_);
  binary::putArray(out, obs_.data(), static_cast<std::size_t>(size_ * obs_dim_));
  binary::putArray(out, next_obs_.data(), static_cast<std::size_t>(size_ * obs_dim_));
  binary::putArray(out, act_.data(), static_cast<std::size_t>(size_ * act_dim_));
  binary::putArray(out, reward_.data(), static_cast<std::size_t>(size_));
  binary::putArray(out, not_done_.data(), static_cast<std::size_t>(size_));
  binary::put(out, steps_added_);
  binary::putArray(out, step_.data(), static_cast<std::size_t>(size_));
  binary::putArray(out, step_legs_.data(), static_cast<std::size_t>(size_));
  binary::putArray(out, leg_.data(), static_cast<std::size_t>(size_));
}

void ReplayBuffer::load(std::istream& in) {
  std::int64_t head[5];
  binary::getArray(in, head, 5);
  const std::int64_t magic = head[0];
  if (!in ||
      (magic != kMagic && magic != kMagicPlain && magic != kMagicCost && magic != kMagicCostSteps))
    throw std::runtime_error("replay buffer data is corrupt (bad header)");
  if (head[1] != capacity_ || head[2] != obs_dim_ || head[3] != act_dim_ || head[4] < 0 ||
      head[4] > capacity_) {
    throw std::runtime_error("replay buffer data has other dimensions (capacity " +
                             std::to_string(head[1]) + ", obs " + std::to_string(head[2]) +
                             ", act " + std::to_string(head[3]) + ")");
  }
  size_ = head[4];
  binary::get(in, next_);
  // The ring's write position: the next add would write there, so out of range is corruption.
  if (!in || next_ < 0 || next_ >= capacity_ || (size_ < capacity_ && next_ != size_)) {
    size_ = next_ = 0;
    throw std::runtime_error("replay buffer data is corrupt (write position out of range)");
  }
  binary::getArray(in, obs_.data(), static_cast<std::size_t>(size_ * obs_dim_));
  binary::getArray(in, next_obs_.data(), static_cast<std::size_t>(size_ * obs_dim_));
  binary::getArray(in, act_.data(), static_cast<std::size_t>(size_ * act_dim_));
  binary::getArray(in, reward_.data(), static_cast<std::size_t>(size_));
  binary::getArray(in, not_done_.data(), static_cast<std::size_t>(size_));
  if (magic == kMagicCost || magic == kMagicCostSteps) {
    std::vector<float> cost(static_cast<std::size_t>(size_));
    binary::getArray(in, cost.data(), cost.size());
  }
  if (magic == kMagic || magic == kMagicCostSteps) {
    binary::get(in, steps_added_);
    binary::getArray(in, step_.data(), static_cast<std::size_t>(size_));
    binary::getArray(in, step_legs_.data(), static_cast<std::size_t>(size_));
    binary::getArray(in, leg_.data(), static_cast<std::size_t>(size_));
    for (std::int64_t i = 0; in && i < size_; ++i) {
      if (step_legs_[i] < 1 || leg_[i] < 0 || leg_[i] >= step_legs_[i] || step_[i] < 0 ||
          step_[i] >= steps_added_) {
        size_ = next_ = 0;
        throw std::runtime_error("replay buffer data is corrupt (step record of row " +
                                 std::to_string(i) + ")");
      }
    }
  } else {  // unknown steps: sampleJointMixed refuses them
    steps_added_ = 0;
    std::fill(step_.begin(), step_.end(), -1);
    std::fill(step_legs_.begin(), step_legs_.end(), 0);
    std::fill(leg_.begin(), leg_.end(), 0);
  }
  if (!in) throw std::runtime_error("replay buffer data is truncated");
}

}  // namespace agsp::learner
