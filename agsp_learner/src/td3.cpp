#include "agsp_learner/td3.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <ostream>
#include <stdexcept>

#include "agsp_learner/replay_buffer.h"

namespace agsp::learner {
namespace {

using torch::Tensor;
constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEps = 1e-8;  // PyTorch's Adam defaults
constexpr std::uint32_t kStateMagic = 0x41475444;           // "AGTD"

// A network whose parameters, gradients, Adam moments and target copy are each one flat
// buffer; the per-layer tensors alias those buffers (from_blob), so optimizer and soft update
// are a few vector ops however many layers there are.
struct FlatNet {
  Tensor flat, grad, m, v, tmp, target;
  std::vector<Tensor> p, t;  // parameters (leaves with .grad aliasing `grad`), target aliases
  std::int64_t adam_step = 0;

  void build(const std::vector<std::vector<std::int64_t>>& shapes) {
    std::int64_t total = 0;
    for (const auto& s : shapes) {
      std::int64_t n = 1;
      for (auto d : s) n *= d;
      total += n;
    }
    const auto opt = torch::TensorOptions().dtype(torch::kFloat32);
    flat = torch::zeros({total}, opt);
    grad = torch::zeros({total}, opt);
    m = torch::zeros({total}, opt);
    v = torch::zeros({total}, opt);
    tmp = torch::zeros({total}, opt);
    target = torch::zeros({total}, opt);
    std::int64_t off = 0;
    for (const auto& s : shapes) {
      std::int64_t n = 1;
      for (auto d : s) n *= d;
      Tensor param = torch::from_blob(flat.data_ptr<float>() + off, s, opt).requires_grad_(true);
      param.mutable_grad() = torch::from_blob(grad.data_ptr<float>() + off, s, opt);
      p.push_back(param);
      t.push_back(torch::from_blob(target.data_ptr<float>() + off, s, opt));
      off += n;
    }
  }

  void adam(double lr) {
    ++adam_step;
    const double bc1 = 1.0 - std::pow(kBeta1, static_cast<double>(adam_step));
    const double bc2 = 1.0 - std::pow(kBeta2, static_cast<double>(adam_step));
    m.mul_(kBeta1).add_(grad, 1.0 - kBeta1);
    v.mul_(kBeta2).addcmul_(grad, grad, 1.0 - kBeta2);
    torch::sqrt_out(tmp, v);
    tmp.div_(std::sqrt(bc2)).add_(kEps);
    flat.addcdiv_(m, tmp, -lr / bc1);
  }

  void setRequiresGrad(bool on) {
    for (auto& x : p) x.requires_grad_(on);
  }
};

// Layer dims of a network: in, hidden..., out.
std::vector<std::int64_t> dims(int in, const std::vector<int>& hidden, int out) {
  std::vector<std::int64_t> d{in};
  for (int h : hidden) d.push_back(h);
  d.push_back(out);
  return d;
}

}  // namespace

struct Td3::Impl {
  Td3Config cfg;
  std::vector<std::int64_t> adims, cdims;
  FlatNet actor, critic;
  std::int64_t critic_updates = 0, actor_updates = 0;
  // Preallocated batch tensors (sampling writes straight into them).
  Tensor obs, act, reward, next_obs, not_done, noise, sa, next_sa;

  explicit Impl(const Td3Config& c) : cfg(c) {
    if (c.obs_dim <= 0 || c.act_dim <= 0 || c.batch <= 0 || c.hidden.empty() || c.policy_delay < 1) {
      throw std::invalid_argument("Td3Config: obs_dim, act_dim, batch, hidden and policy_delay must be positive");
    }
    for (int h : c.hidden) {
      if (h <= 0) throw std::invalid_argument("Td3Config.hidden: layer sizes must be positive");
    }
    adims = dims(c.obs_dim, c.hidden, c.act_dim);
    cdims = dims(c.obs_dim + c.act_dim, c.hidden, 1);
    std::vector<std::vector<std::int64_t>> ashapes, cshapes;
    for (std::size_t k = 0; k + 1 < adims.size(); ++k) {
      ashapes.push_back({adims[k], adims[k + 1]});
      ashapes.push_back({adims[k + 1]});
    }
    for (std::size_t k = 0; k + 1 < cdims.size(); ++k) {
      cshapes.push_back({2, cdims[k], cdims[k + 1]});
      cshapes.push_back({2, 1, cdims[k + 1]});
    }
    actor.build(ashapes);
    critic.build(cshapes);
    // nn.Linear's default initialization: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for W and b.
    torch::manual_seed(c.seed);
    torch::NoGradGuard ng;
    for (std::size_t k = 0; k + 1 < adims.size(); ++k) {
      const double bound = 1.0 / std::sqrt(static_cast<double>(adims[k]));
      actor.p[2 * k].uniform_(-bound, bound);
      actor.p[2 * k + 1].uniform_(-bound, bound);
    }
    for (std::size_t k = 0; k + 1 < cdims.size(); ++k) {
      const double bound = 1.0 / std::sqrt(static_cast<double>(cdims[k]));
      critic.p[2 * k].uniform_(-bound, bound);
      critic.p[2 * k + 1].uniform_(-bound, bound);
    }
    actor.target.copy_(actor.flat);
    critic.target.copy_(critic.flat);
    const auto f = torch::TensorOptions().dtype(torch::kFloat32);
    const int b = c.batch;
    obs = torch::zeros({b, c.obs_dim}, f);
    next_obs = torch::zeros({b, c.obs_dim}, f);
    act = torch::zeros({b, c.act_dim}, f);
    reward = torch::zeros({b, 1}, f);
    not_done = torch::zeros({b, 1}, f);
    noise = torch::zeros({b, c.act_dim}, f);
    sa = torch::zeros({b, c.obs_dim + c.act_dim}, f);
    next_sa = torch::zeros({b, c.obs_dim + c.act_dim}, f);
  }

  static Tensor actorForward(const std::vector<Tensor>& p, Tensor h) {
    const std::size_t layers = p.size() / 2;
    for (std::size_t k = 0; k < layers; ++k) {
      h = torch::addmm(p[2 * k + 1], h, p[2 * k]);
      h = (k + 1 < layers) ? torch::relu(h) : torch::tanh(h);
    }
    return h;
  }

  // Both critics at once: [B, in] -> [2, B, 1].
  static Tensor twinForward(const std::vector<Tensor>& p, const Tensor& x) {
    const std::size_t layers = p.size() / 2;
    Tensor h = x.unsqueeze(0).expand({2, x.size(0), x.size(1)});
    for (std::size_t k = 0; k < layers; ++k) {
      h = torch::baddbmm(p[2 * k + 1], h, p[2 * k]);
      if (k + 1 < layers) h = torch::relu(h);
    }
    return h;
  }

  // Critic 1 only: [B, in] -> [B, 1].
  static Tensor q1Forward(const std::vector<Tensor>& p, Tensor h) {
    const std::size_t layers = p.size() / 2;
    for (std::size_t k = 0; k < layers; ++k) {
      h = torch::addmm(p[2 * k + 1].select(0, 0), h, p[2 * k].select(0, 0));
      if (k + 1 < layers) h = torch::relu(h);
    }
    return h;
  }

  // Target y; expects next_obs, reward, not_done, noise filled for `rows`.
  Tensor target(const Tensor& r, const Tensor& next, const Tensor& nd, const Tensor* eps) {
    torch::NoGradGuard ng;
    Tensor na = actorForward(actor.t, next);
    if (eps) na = (na + (*eps * cfg.policy_noise).clamp_(-cfg.noise_clip, cfg.noise_clip)).clamp_(-1.0, 1.0);
    Tensor x = torch::cat({next, na}, 1);
    Tensor q = twinForward(critic.t, x);
    return r + cfg.gamma * nd * torch::min(q[0], q[1]);
  }

  Td3Losses step(bool with_noise) {
    Td3Losses out;
    Tensor y;
    {
      torch::NoGradGuard ng;
      Tensor na = actorForward(actor.t, next_obs);
      if (with_noise) {
        na.add_(noise.mul(cfg.policy_noise).clamp_(-cfg.noise_clip, cfg.noise_clip)).clamp_(-1.0, 1.0);
      }
      torch::cat_out(next_sa, {next_obs, na}, 1);
      Tensor q = twinForward(critic.t, next_sa);
      y = torch::min(q[0], q[1]).mul_(not_done).mul_(cfg.gamma).add_(reward);
      torch::cat_out(sa, {obs, act}, 1);
    }
    // Sum of both critics' mean squared errors, as in Fujimoto et al.
    Tensor q = twinForward(critic.p, sa);
    Tensor closs = (q - y.unsqueeze(0)).pow(2).mean().mul(2.0);
    critic.grad.zero_();
    closs.backward();
    {
      torch::NoGradGuard ng;
      critic.adam(cfg.critic_lr);
    }
    out.critic = closs.item<double>();
    ++critic_updates;

    if (critic_updates % cfg.policy_delay == 0) {
      critic.setRequiresGrad(false);  // no critic weight gradients in the actor step
      Tensor a = actorForward(actor.p, obs);
      Tensor aloss = -q1Forward(critic.p, torch::cat({obs, a}, 1)).mean();
      actor.grad.zero_();
      aloss.backward();
      critic.setRequiresGrad(true);
      torch::NoGradGuard ng;
      actor.adam(cfg.actor_lr);
      actor.target.lerp_(actor.flat, cfg.tau);
      critic.target.lerp_(critic.flat, cfg.tau);
      out.actor = aloss.item<double>();
      out.actor_updated = true;
      ++actor_updates;
    }
    return out;
  }

  FlatNet& net(Net n) { return (n == Net::kActor || n == Net::kActorTarget) ? actor : critic; }
  static bool isTarget(Net n) { return n == Net::kActorTarget || n == Net::kCriticTarget; }
};

Td3::Td3(const Td3Config& config) : impl_(std::make_unique<Impl>(config)) {}
Td3::~Td3() = default;

const Td3Config& Td3::config() const { return impl_->cfg; }

void Td3::act(const float* obs, int rows, float* out) const {
  c10::InferenceMode guard;
  Tensor x = torch::from_blob(const_cast<float*>(obs), {rows, impl_->cfg.obs_dim});
  Tensor a = Impl::actorForward(impl_->actor.p, x).contiguous();
  std::memcpy(out, a.data_ptr<float>(), sizeof(float) * rows * impl_->cfg.act_dim);
}

Td3Losses Td3::update(const ReplayBuffer& buffer, std::mt19937_64& rng) {
  auto& m = *impl_;
  if (buffer.obsDim() != m.cfg.obs_dim || buffer.actDim() != m.cfg.act_dim) {
    throw std::invalid_argument("Td3::update: replay buffer dimensions differ from the networks'");
  }
  buffer.sample(m.cfg.batch, rng, m.obs.data_ptr<float>(), m.act.data_ptr<float>(), m.reward.data_ptr<float>(),
                m.next_obs.data_ptr<float>(), m.not_done.data_ptr<float>());
  std::normal_distribution<float> normal(0.0f, 1.0f);
  float* n = m.noise.data_ptr<float>();
  for (int i = 0; i < m.cfg.batch * m.cfg.act_dim; ++i) n[i] = normal(rng);
  return m.step(true);
}

Td3Losses Td3::updateOnBatch(const float* obs, const float* act, const float* reward, const float* next_obs,
                             const float* not_done, const float* noise) {
  auto& m = *impl_;
  const std::size_t b = m.cfg.batch;
  std::memcpy(m.obs.data_ptr<float>(), obs, sizeof(float) * b * m.cfg.obs_dim);
  std::memcpy(m.next_obs.data_ptr<float>(), next_obs, sizeof(float) * b * m.cfg.obs_dim);
  std::memcpy(m.act.data_ptr<float>(), act, sizeof(float) * b * m.cfg.act_dim);
  std::memcpy(m.reward.data_ptr<float>(), reward, sizeof(float) * b);
  std::memcpy(m.not_done.data_ptr<float>(), not_done, sizeof(float) * b);
  if (noise) std::memcpy(m.noise.data_ptr<float>(), noise, sizeof(float) * b * m.cfg.act_dim);
  return m.step(noise != nullptr);
}

std::vector<float> Td3::targetQ(const float* reward, const float* next_obs, const float* not_done,
                                const float* noise, int rows) const {
  auto& m = *impl_;
  Tensor r = torch::from_blob(const_cast<float*>(reward), {rows, 1});
  Tensor nx = torch::from_blob(const_cast<float*>(next_obs), {rows, m.cfg.obs_dim});
  Tensor nd = torch::from_blob(const_cast<float*>(not_done), {rows, 1});
  Tensor eps;
  if (noise) eps = torch::from_blob(const_cast<float*>(noise), {rows, m.cfg.act_dim});
  Tensor y = m.target(r, nx, nd, noise ? &eps : nullptr).contiguous();
  return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + rows);
}

std::vector<float> Td3::criticValues(const float* obs, const float* act, int rows) const {
  auto& m = *impl_;
  torch::NoGradGuard ng;
  Tensor x = torch::cat({torch::from_blob(const_cast<float*>(obs), {rows, m.cfg.obs_dim}),
                         torch::from_blob(const_cast<float*>(act), {rows, m.cfg.act_dim})},
                        1);
  Tensor q = Impl::twinForward(m.critic.p, x).squeeze(2).t().contiguous();  // [rows, 2]
  return std::vector<float>(q.data_ptr<float>(), q.data_ptr<float>() + 2 * rows);
}

std::vector<float> Td3::parameters(Net net) const {
  const FlatNet& n = impl_->net(net);
  const Tensor& t = Impl::isTarget(net) ? n.target : n.flat;
  return std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
}

void Td3::setParameters(Net net, const std::vector<float>& values) {
  FlatNet& n = impl_->net(net);
  Tensor& t = Impl::isTarget(net) ? n.target : n.flat;
  if (static_cast<std::int64_t>(values.size()) != t.numel()) {
    throw std::invalid_argument("Td3::setParameters: expected " + std::to_string(t.numel()) + " values, got " +
                                std::to_string(values.size()));
  }
  std::memcpy(t.data_ptr<float>(), values.data(), sizeof(float) * values.size());
}

std::int64_t Td3::criticUpdates() const { return impl_->critic_updates; }
std::int64_t Td3::actorUpdates() const { return impl_->actor_updates; }

namespace {
void writeTensor(std::ostream& out, const Tensor& t) {
  const std::int64_t n = t.numel();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(t.data_ptr<float>()), static_cast<std::streamsize>(n * sizeof(float)));
}
void readTensor(std::istream& in, Tensor& t, const char* what) {
  std::int64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n != t.numel()) throw std::runtime_error(std::string("TD3 state: ") + what + " has the wrong size");
  in.read(reinterpret_cast<char*>(t.data_ptr<float>()), static_cast<std::streamsize>(n * sizeof(float)));
  if (!in) throw std::runtime_error(std::string("TD3 state: ") + what + " is truncated");
}
}  // namespace

void Td3::save(std::ostream& out) const {
  const auto& m = *impl_;
  const std::int64_t head[6] = {kStateMagic, m.cfg.obs_dim, m.cfg.act_dim, m.actor.flat.numel(),
                                m.critic.flat.numel(), 0};
  out.write(reinterpret_cast<const char*>(head), sizeof(head));
  const std::int64_t counters[4] = {m.critic_updates, m.actor_updates, m.actor.adam_step, m.critic.adam_step};
  out.write(reinterpret_cast<const char*>(counters), sizeof(counters));
  for (const FlatNet* n : {&m.actor, &m.critic}) {
    for (const Tensor* t : {&n->flat, &n->target, &n->m, &n->v}) writeTensor(out, *t);
  }
}

void Td3::load(std::istream& in) {
  auto& m = *impl_;
  std::int64_t head[6];
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  if (!in || head[0] != kStateMagic) throw std::runtime_error("TD3 state: bad header (not a TD3 state)");
  if (head[1] != m.cfg.obs_dim || head[2] != m.cfg.act_dim || head[3] != m.actor.flat.numel() ||
      head[4] != m.critic.flat.numel()) {
    throw std::runtime_error("TD3 state: saved networks have other dimensions (obs " + std::to_string(head[1]) +
                             ", act " + std::to_string(head[2]) + ")");
  }
  std::int64_t counters[4];
  in.read(reinterpret_cast<char*>(counters), sizeof(counters));
  torch::NoGradGuard ng;
  for (FlatNet* n : {&m.actor, &m.critic}) {
    readTensor(in, n->flat, "parameters");
    readTensor(in, n->target, "target parameters");
    readTensor(in, n->m, "Adam first moment");
    readTensor(in, n->v, "Adam second moment");
  }
  m.critic_updates = counters[0];
  m.actor_updates = counters[1];
  m.actor.adam_step = counters[2];
  m.critic.adam_step = counters[3];
}

void Td3::exportActor(const std::string& path) const {
  torch::serialize::OutputArchive archive;
  const auto& p = impl_->actor.p;
  for (std::size_t k = 0; k < p.size() / 2; ++k) {
    archive.write("layers." + std::to_string(k) + ".weight", p[2 * k].detach().t().contiguous().clone());
    archive.write("layers." + std::to_string(k) + ".bias", p[2 * k + 1].detach().clone());
  }
  // Write then rename: a controller hot-swapping weights never reads a half-written file.
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

std::vector<Td3::MatmulShape> Td3::matmulShapes(const Td3Config& c) {
  const auto a = dims(c.obs_dim, c.hidden, c.act_dim);
  const auto q = dims(c.obs_dim + c.act_dim, c.hidden, 1);
  const std::int64_t b = c.batch;
  std::vector<MatmulShape> out;
  // forward (B x in)(in x out); weight grad (in x B)(B x out); input grad (B x out)(out x in)
  auto fwd = [&](const std::vector<std::int64_t>& d, double n) {
    for (std::size_t k = 0; k + 1 < d.size(); ++k) out.push_back({b, d[k], d[k + 1], n});
  };
  auto wgrad = [&](const std::vector<std::int64_t>& d, double n) {
    for (std::size_t k = 0; k + 1 < d.size(); ++k) out.push_back({d[k], b, d[k + 1], n});
  };
  auto igrad = [&](const std::vector<std::int64_t>& d, double n, bool first) {
    for (std::size_t k = first ? 0 : 1; k + 1 < d.size(); ++k) out.push_back({b, d[k + 1], d[k], n});
  };
  // Every update: target actor, both target critics, both critics, critic backward.
  fwd(a, 1);
  fwd(q, 4);
  wgrad(q, 2);
  igrad(q, 2, false);
  // Every policy_delay-th update: actor forward, Q1 forward and input grads (no weight grads),
  // actor backward.
  const double d = 1.0 / c.policy_delay;
  fwd(a, d);
  fwd(q, d);
  igrad(q, d, true);
  wgrad(a, d);
  igrad(a, d, false);
  return out;
}

void useSingleThread() { at::set_num_threads(1); }

}  // namespace agsp::learner
