#include "agsp_learner/n_step.h"

#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

namespace agsp::learner {

NStepQueue::NStepQueue(int n, double gamma, int rows, int obs_dim, int act_dim)
    : n_(n), rows_(rows), obs_dim_(obs_dim), act_dim_(act_dim), gamma_(gamma) {
  if (n < 1 || rows < 1 || obs_dim < 1 || act_dim < 1)
    throw std::invalid_argument("NStepQueue: n, rows and dimensions must be positive");
  last_next_obs_.assign(static_cast<std::size_t>(rows) * obs_dim, 0.0f);
}

void NStepQueue::emitOldest(bool terminal, ReplayBuffer& out) {
  // Summed in double from the newest end, cast once: with n = 1 the stored reward is exactly
  // the 1-step float(r).
  double ret = 0.0;
  for (auto it = steps_.rbegin(); it != steps_.rend(); ++it) ret = it->reward + gamma_ * ret;
  double weight = 0.0;
  if (!terminal) {
    weight = 1.0;
    for (std::size_t k = 1; k < steps_.size(); ++k) weight *= gamma_;
  }
  const Step& s = steps_.front();
  out.addRowsBootstrapped(rows_, s.obs.data(), s.act.data(), static_cast<float>(ret),
                          last_next_obs_.data(), static_cast<float>(weight));
  steps_.pop_front();
}

void NStepQueue::push(const float* obs, const float* act, double reward, const float* next_obs,
                      bool terminal, bool truncated, ReplayBuffer& out) {
  const std::size_t no = static_cast<std::size_t>(rows_) * obs_dim_;
  const std::size_t na = static_cast<std::size_t>(rows_) * act_dim_;
  steps_.push_back(
      Step{std::vector<float>(obs, obs + no), std::vector<float>(act, act + na), reward});
  last_next_obs_.assign(next_obs, next_obs + no);
  if (terminal || truncated) {
    while (!steps_.empty()) emitOldest(terminal, out);
  } else if (pending() == n_) {
    emitOldest(false, out);
  }
}

void NStepQueue::flush(ReplayBuffer& out) {
  while (!steps_.empty()) emitOldest(false, out);
}

namespace {
constexpr std::uint32_t kMagic = 0x4147534e;  // "AGSN"

template <typename T>
void put(std::ostream& o, const T& v) {
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void get(std::istream& i, T& v) {
  i.read(reinterpret_cast<char*>(&v), sizeof(T));
}
void putFloats(std::ostream& o, const std::vector<float>& v) {
  o.write(reinterpret_cast<const char*>(v.data()),
          static_cast<std::streamsize>(v.size() * sizeof(float)));
}
void getFloats(std::istream& i, std::vector<float>& v) {
  i.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
}
}  // namespace

void NStepQueue::save(std::ostream& out) const {
  put(out, kMagic);
  const std::int32_t head[5] = {n_, rows_, obs_dim_, act_dim_, pending()};
  out.write(reinterpret_cast<const char*>(head), sizeof(head));
  putFloats(out, last_next_obs_);
  for (const Step& s : steps_) {
    putFloats(out, s.obs);
    putFloats(out, s.act);
    put(out, s.reward);
  }
}

void NStepQueue::load(std::istream& in) {
  std::uint32_t magic = 0;
  get(in, magic);
  std::int32_t head[5] = {0, 0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  if (!in || magic != kMagic) throw std::runtime_error("n-step queue data is corrupt (bad header)");
  if (head[0] != n_ || head[1] != rows_ || head[2] != obs_dim_ || head[3] != act_dim_ ||
      head[4] < 0 || head[4] >= n_)
    throw std::runtime_error("n-step queue data has another shape (n " + std::to_string(head[0]) +
                             ", " + std::to_string(head[4]) + " pending steps)");
  getFloats(in, last_next_obs_);
  steps_.clear();
  for (int k = 0; k < head[4]; ++k) {
    Step s{std::vector<float>(static_cast<std::size_t>(rows_) * obs_dim_),
           std::vector<float>(static_cast<std::size_t>(rows_) * act_dim_), 0.0};
    getFloats(in, s.obs);
    getFloats(in, s.act);
    get(in, s.reward);
    steps_.push_back(std::move(s));
  }
  if (!in) throw std::runtime_error("n-step queue data is truncated");
}

}  // namespace agsp::learner
