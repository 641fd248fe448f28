#include "agsp_learner/td3.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "agsp_learner/replay_buffer.h"
#include "agsp_msgs/atomic_file.h"
#include "agsp_msgs/binary_io.h"

namespace agsp::learner {
namespace {

using torch::Tensor;
constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEps = 1e-8;  // PyTorch's Adam defaults
constexpr std::uint32_t kStateMagic = 0x41475444;           // "AGTD"

// A network whose parameters, gradients, Adam moments and target copy are each one flat
// buffer; the per-layer tensors alias those buffers (from_blob), so optimizer and soft update
// are a few vector ops however many layers there are. Layer k holds W [G, d_k, d_k+1] and
// b [G, 1, d_k+1] for G parallel copies (G = 1 actor, G = 2 twin critics).
struct FlatNet {
  Tensor flat, grad, m, v, tmp, target;
  std::vector<Tensor> w, b, gw, gb, tw, tb;  // online, gradient and target views per layer
  std::int64_t adam_step = 0;

  void build(int groups, const std::vector<std::int64_t>& d) {
    std::int64_t total = 0;
    for (std::size_t k = 0; k + 1 < d.size(); ++k) total += groups * (d[k] * d[k + 1] + d[k + 1]);
    const auto opt = torch::TensorOptions().dtype(torch::kFloat32);
    flat = torch::zeros({total}, opt);
    grad = torch::zeros({total}, opt);
    m = torch::zeros({total}, opt);
    v = torch::zeros({total}, opt);
    tmp = torch::zeros({total}, opt);
    target = torch::zeros({total}, opt);
    std::int64_t off = 0;
    auto view = [&](Tensor& base, std::int64_t o, std::vector<std::int64_t> shape) {
      return torch::from_blob(base.data_ptr<float>() + o, shape, opt);
    };
    for (std::size_t k = 0; k + 1 < d.size(); ++k) {
      const std::vector<std::int64_t> ws{groups, d[k], d[k + 1]}, bs{groups, 1, d[k + 1]};
      w.push_back(view(flat, off, ws));
      gw.push_back(view(grad, off, ws));
      tw.push_back(view(target, off, ws));
      off += groups * d[k] * d[k + 1];
      b.push_back(view(flat, off, bs));
      gb.push_back(view(grad, off, bs));
      tb.push_back(view(target, off, bs));
      off += groups * d[k + 1];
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
};

// Activations and gradients of one use of an MLP (G groups, batch B), preallocated: the
// update runs without autograd, allocation or graph bookkeeping.
struct MlpPass {
  std::vector<Tensor> act, dz;  // per layer [G, B, d_k+1]: output, gradient before activation
  Tensor din;                   // [G, B, d_0]: gradient with respect to the input
  Tensor input;                 // [G, B, d_0] view of the (shared) input

  MlpPass(int groups, int batch, const std::vector<std::int64_t>& d) {
    for (std::size_t k = 0; k + 1 < d.size(); ++k) {
      act.push_back(torch::zeros({groups, batch, d[k + 1]}));
      dz.push_back(torch::zeros({groups, batch, d[k + 1]}));
    }
    din = torch::zeros({groups, batch, d[0]});
  }
};

enum class OutAct { kLinear, kTanh };

// ReLU hidden layers; returns the last layer's output [G, B, d_L].
const Tensor& mlpForward(const std::vector<Tensor>& w, const std::vector<Tensor>& b, const Tensor& x, OutAct out,
                         MlpPass& pass) {
  pass.input = x.unsqueeze(0).expand({w[0].size(0), x.size(0), x.size(1)});
  const std::size_t layers = w.size();
  for (std::size_t k = 0; k < layers; ++k) {
    torch::baddbmm_out(pass.act[k], b[k], k ? pass.act[k - 1] : pass.input, w[k]);
    if (k + 1 < layers) {
      pass.act[k].relu_();
    } else if (out == OutAct::kTanh) {
      pass.act[k].tanh_();
    }
  }
  return pass.act.back();
}

// Back-propagates dout through the pass; weight gradients (if gw) overwrite gw/gb, the input
// gradient (if wanted) lands in pass.din.
void mlpBackward(const std::vector<Tensor>& w, const Tensor& dout, OutAct out, MlpPass& pass,
                 std::vector<Tensor>* gw, std::vector<Tensor>* gb, bool input_grad) {
  const std::size_t layers = w.size();
  Tensor& dz = pass.dz[layers - 1];
  if (out == OutAct::kTanh) {  // d tanh = 1 - tanh^2
    torch::mul_out(dz, pass.act[layers - 1], pass.act[layers - 1]);
    dz.neg_().add_(1.0).mul_(dout);
  } else {
    dz.copy_(dout);
  }
  for (std::size_t k = layers; k-- > 0;) {
    const Tensor& in = k ? pass.act[k - 1] : pass.input;
    if (gw) {
      torch::bmm_out((*gw)[k], in.transpose(1, 2), pass.dz[k]);
      torch::sum_out((*gb)[k], pass.dz[k], {1}, true);
    }
    if (k > 0) {
      Tensor& d = pass.dz[k - 1];
      torch::bmm_out(d, pass.dz[k], w[k].transpose(1, 2));
      at::threshold_backward_out(d, d, pass.act[k - 1], 0.0);  // ReLU
    } else if (input_grad) {
      torch::bmm_out(pass.din, pass.dz[0], w[0].transpose(1, 2));
    }
  }
}

// Views of group 0 only (critic 1).
std::vector<Tensor> firstGroup(const std::vector<Tensor>& v) {
  std::vector<Tensor> out;
  for (const auto& t : v) out.push_back(t.narrow(0, 0, 1));
  return out;
}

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
  std::vector<Tensor> q1_w, q1_b;  // critic 1 views for the actor step
  std::int64_t critic_updates = 0, actor_updates = 0;
  // Preallocated batch tensors (sampling writes straight into them) and passes.
  Tensor obs, act, reward, next_obs, not_done, noise, sa, next_sa, sa_pi, y, dq, dq1;
  MlpPass target_actor_pass, target_critic_pass, critic_pass, actor_pass, q1_pass;

  int joint;  // legs whose actions the critic sees (1: its own only)
  int step_rows = 1;         // rows per env step in the buffer (joint > 1)
  std::vector<int> offsets;  // joint > 1: the legs seen, as offsets from the own leg
  double termination_penalty = 0.0;

  explicit Impl(const Td3Config& c)
      : cfg(validated(c)),
        adims(dims(c.obs_dim, c.hidden, c.act_dim)),
        cdims(dims(c.obs_dim + c.act_dim * c.joint_legs, c.hidden, 1)),
        target_actor_pass(1, c.batch * c.joint_legs, adims),
        target_critic_pass(2, c.batch, cdims),
        critic_pass(2, c.batch, cdims),
        actor_pass(1, c.batch, adims),
        q1_pass(1, c.batch, cdims) {
    actor.build(1, adims);
    critic.build(2, cdims);
    q1_w = firstGroup(critic.w);
    q1_b = firstGroup(critic.b);
    // nn.Linear's default initialization: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for W and b.
    torch::manual_seed(c.seed);
    torch::NoGradGuard ng;
    for (FlatNet* n : {&actor, &critic}) {
      for (std::size_t k = 0; k < n->w.size(); ++k) {
        const double bound = 1.0 / std::sqrt(static_cast<double>(n->w[k].size(1)));
        n->w[k].uniform_(-bound, bound);
        n->b[k].uniform_(-bound, bound);
      }
      n->target.copy_(n->flat);
    }
    const int b = c.batch;
    joint = c.joint_legs;
    step_rows = c.step_rows > 0 ? c.step_rows : c.joint_legs;
    offsets = c.joint_offsets;
    if (offsets.empty())
      for (int k = 0; k < joint; ++k) offsets.push_back(k);
    const int qin = c.obs_dim + c.act_dim * joint;
    obs = torch::zeros({b, c.obs_dim});
    next_obs = torch::zeros({b * joint, c.obs_dim});  // joint > 1: every leg's next obs, own first
    act = torch::zeros({b, c.act_dim * joint});
    reward = torch::zeros({b, 1});
    not_done = torch::zeros({b, 1});
    noise = torch::zeros({b * joint, c.act_dim});
    sa = torch::zeros({b, qin});
    next_sa = torch::zeros({b, qin});
    sa_pi = torch::zeros({b, qin});
    y = torch::zeros({b, 1});
    dq = torch::zeros({2, b, 1});
    dq1 = torch::full({1, b, 1}, -1.0 / b);  // d(-mean Q1)/dQ1
  }

  static const Td3Config& validated(const Td3Config& c) {
    if (c.obs_dim <= 0 || c.act_dim <= 0 || c.batch <= 0 || c.hidden.empty() || c.policy_delay < 1 ||
        c.joint_legs < 1) {
      throw std::invalid_argument("Td3Config: obs_dim, act_dim, batch, hidden and policy_delay must be positive");
    }
    if (!c.joint_offsets.empty() &&
        (static_cast<int>(c.joint_offsets.size()) != c.joint_legs || c.joint_offsets[0] != 0))
      throw std::invalid_argument(
          "Td3Config.joint_offsets: joint_legs offsets, the module's own leg (0) first");
    for (int h : c.hidden) {
      if (h <= 0) throw std::invalid_argument("Td3Config.hidden: layer sizes must be positive");
    }
    return c;
  }

  // Inference paths (any row count; allocate, not used per update).
  static Tensor actorForward(const std::vector<Tensor>& w, const std::vector<Tensor>& b, Tensor h) {
    for (std::size_t k = 0; k < w.size(); ++k) {
      h = torch::addmm(b[k][0], h, w[k][0]);
      h = (k + 1 < w.size()) ? torch::relu(h) : torch::tanh(h);
    }
    return h;
  }
  static Tensor twinForward(const std::vector<Tensor>& w, const std::vector<Tensor>& b, const Tensor& x) {
    Tensor h = x.unsqueeze(0).expand({2, x.size(0), x.size(1)});
    for (std::size_t k = 0; k < w.size(); ++k) {
      h = torch::baddbmm(b[k], h, w[k]);
      if (k + 1 < w.size()) h = torch::relu(h);
    }
    return h;
  }

  // y = r + gamma * not_done * min(Q1', Q2')(s', clip(pi'(s') + clip(noise))), from the batch
  // tensors next_obs, reward, not_done and noise (scaled in place) into y.
  void computeTarget(bool with_noise) {
    torch::NoGradGuard ng;
    Tensor na = mlpForward(actor.tw, actor.tb, next_obs, OutAct::kTanh, target_actor_pass)[0];
    if (with_noise) {
      noise.mul_(cfg.policy_noise).clamp_(-cfg.noise_clip, cfg.noise_clip);
      na.add_(noise).clamp_(-1.0, 1.0);
    }
    const int b = cfg.batch;
    if (joint == 1) {
      torch::cat_out(next_sa, {next_obs, na}, 1);
    } else {  // own next obs, then every leg's target action (own first)
      torch::cat_out(next_sa, {next_obs.view({b, joint, cfg.obs_dim}).select(1, 0), na.view({b, joint * cfg.act_dim})}, 1);
    }
    const Tensor& qt = mlpForward(critic.tw, critic.tb, next_sa, OutAct::kLinear, target_critic_pass);
    torch::min_out(y, qt[0], qt[1]);
    y.mul_(not_done).mul_(cfg.gamma).add_(reward);
    if (termination_penalty != 0.0) {
      float* yp = y.data_ptr<float>();
      const float* nd = not_done.data_ptr<float>();
      const float p = static_cast<float>(termination_penalty);
      for (std::int64_t i = 0; i < y.size(0); ++i)
        if (nd[i] == 0.0f) yp[i] -= p;
    }
  }

  Td3Losses step(bool with_noise) {
    computeTarget(with_noise);
    torch::NoGradGuard ng;
    Td3Losses out;
    // Critics: loss = sum over both of mean (Q - y)^2, as in Fujimoto et al.
    torch::cat_out(sa, {obs, act}, 1);
    const Tensor& q = mlpForward(critic.w, critic.b, sa, OutAct::kLinear, critic_pass);
    torch::sub_out(dq, q, y);
    out.critic = dq.pow(2).sum().item<double>() / cfg.batch;
    dq.mul_(2.0 / cfg.batch);
    mlpBackward(critic.w, dq, OutAct::kLinear, critic_pass, &critic.gw, &critic.gb, false);
    critic.adam(cfg.critic_lr);
    ++critic_updates;

    if (critic_updates % cfg.policy_delay == 0) {
      // Actor: maximize Q1(s, pi(s)); only the action part of Q1's input gradient is needed and
      // no critic weight gradient is computed.
      const Tensor& a = mlpForward(actor.w, actor.b, obs, OutAct::kTanh, actor_pass);
      if (joint == 1) {
        torch::cat_out(sa_pi, {obs, a[0]}, 1);
      } else {  // own action from the actor, the other legs' from the replay
        torch::cat_out(sa_pi, {obs, a[0], act.narrow(1, cfg.act_dim, (joint - 1) * cfg.act_dim)}, 1);
      }
      const Tensor& q1 = mlpForward(q1_w, q1_b, sa_pi, OutAct::kLinear, q1_pass);
      out.actor = -q1.mean().item<double>();
      mlpBackward(q1_w, dq1, OutAct::kLinear, q1_pass, nullptr, nullptr, true);
      mlpBackward(actor.w, q1_pass.din.narrow(2, cfg.obs_dim, cfg.act_dim), OutAct::kTanh,
                  actor_pass, &actor.gw, &actor.gb, false);
      actor.adam(cfg.actor_lr);
      actor.target.lerp_(actor.flat, cfg.tau);
      critic.target.lerp_(critic.flat, cfg.tau);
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
  Tensor a = Impl::actorForward(impl_->actor.w, impl_->actor.b, x).contiguous();
  std::memcpy(out, a.data_ptr<float>(), sizeof(float) * rows * impl_->cfg.act_dim);
}

Td3Losses Td3::update(const ReplayBuffer& buffer, std::mt19937_64& rng) {
  auto& m = *impl_;
  if (buffer.obsDim() != m.cfg.obs_dim || buffer.actDim() != m.cfg.act_dim) {
    throw std::invalid_argument("Td3::update: replay buffer dimensions differ from the networks'");
  }
  if (m.joint == 1) {
    buffer.sample(m.cfg.batch, rng, m.obs.data_ptr<float>(), m.act.data_ptr<float>(),
                  m.reward.data_ptr<float>(), m.next_obs.data_ptr<float>(),
                  m.not_done.data_ptr<float>());
  } else if (m.cfg.mixed_steps) {
    buffer.sampleJointMixed(m.cfg.batch, m.offsets, rng, m.obs.data_ptr<float>(),
                            m.act.data_ptr<float>(), m.reward.data_ptr<float>(),
                            m.next_obs.data_ptr<float>(), m.not_done.data_ptr<float>());
  } else {
    buffer.sampleJoint(m.cfg.batch, m.step_rows, m.offsets, rng, m.obs.data_ptr<float>(),
                       m.act.data_ptr<float>(), m.reward.data_ptr<float>(),
                       m.next_obs.data_ptr<float>(), m.not_done.data_ptr<float>());
  }
  std::normal_distribution<float> normal(0.0f, 1.0f);
  float* n = m.noise.data_ptr<float>();
  for (int i = 0; i < m.cfg.batch * m.joint * m.cfg.act_dim; ++i) n[i] = normal(rng);
  return m.step(true);
}

Td3Losses Td3::updateOnBatch(const float* obs, const float* act, const float* reward, const float* next_obs,
                             const float* not_done, const float* noise) {
  auto& m = *impl_;
  if (m.joint != 1) throw std::logic_error("Td3::updateOnBatch supports the local critic only");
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
  if (m.joint != 1) throw std::logic_error("Td3::targetQ supports the local critic only");
  if (rows != m.cfg.batch) throw std::invalid_argument("Td3::targetQ: rows must equal the batch size");
  // The update's own target code, on the update's batch tensors.
  std::memcpy(m.reward.data_ptr<float>(), reward, sizeof(float) * rows);
  std::memcpy(m.next_obs.data_ptr<float>(), next_obs, sizeof(float) * rows * m.cfg.obs_dim);
  std::memcpy(m.not_done.data_ptr<float>(), not_done, sizeof(float) * rows);
  if (noise) std::memcpy(m.noise.data_ptr<float>(), noise, sizeof(float) * rows * m.cfg.act_dim);
  m.computeTarget(noise != nullptr);
  return std::vector<float>(m.y.data_ptr<float>(), m.y.data_ptr<float>() + rows);
}

std::vector<float> Td3::criticValues(const float* obs, const float* act, int rows) const {
  auto& m = *impl_;
  torch::NoGradGuard ng;
  Tensor x = torch::cat({torch::from_blob(const_cast<float*>(obs), {rows, m.cfg.obs_dim}),
                         torch::from_blob(const_cast<float*>(act), {rows, m.cfg.act_dim * m.joint})},
                        1);
  Tensor q = Impl::twinForward(m.critic.w, m.critic.b, x).squeeze(2).t().contiguous();  // [rows, 2]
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
void Td3::setTerminationPenalty(double penalty) {
  if (!(penalty >= 0.0) || !std::isfinite(penalty))
    throw std::invalid_argument("Td3: the termination penalty must be a finite number >= 0");
  impl_->termination_penalty = penalty;
}
double Td3::terminationPenalty() const { return impl_->termination_penalty; }

namespace {
void writeTensor(std::ostream& out, const Tensor& t) {
  const std::int64_t n = t.numel();
  binary::put(out, n);
  binary::putArray(out, t.data_ptr<float>(), static_cast<std::size_t>(n));
}
void readTensor(std::istream& in, Tensor& t, const char* what) {
  std::int64_t n = 0;
  binary::get(in, n);
  if (!in || n != t.numel()) throw std::runtime_error(std::string("TD3 state: ") + what + " has the wrong size");
  binary::getArray(in, t.data_ptr<float>(), static_cast<std::size_t>(n));
  if (!in) throw std::runtime_error(std::string("TD3 state: ") + what + " is truncated");
}
}  // namespace

void Td3::save(std::ostream& out) const {
  const auto& m = *impl_;
  const std::int64_t head[6] = {kStateMagic, m.cfg.obs_dim, m.cfg.act_dim, m.actor.flat.numel(),
                                m.critic.flat.numel(), 0};
  binary::putArray(out, head, 6);
  const std::int64_t counters[4] = {m.critic_updates, m.actor_updates, m.actor.adam_step, m.critic.adam_step};
  binary::putArray(out, counters, 4);
  for (const FlatNet* n : {&m.actor, &m.critic}) {
    for (const Tensor* t : {&n->flat, &n->target, &n->m, &n->v}) writeTensor(out, *t);
  }
}

void Td3::load(std::istream& in) {
  auto& m = *impl_;
  std::int64_t head[6];
  binary::getArray(in, head, 6);
  if (!in || head[0] != kStateMagic) throw std::runtime_error("TD3 state: bad header (not a TD3 state)");
  if (head[1] != m.cfg.obs_dim || head[2] != m.cfg.act_dim || head[3] != m.actor.flat.numel() ||
      head[4] != m.critic.flat.numel()) {
    throw std::runtime_error("TD3 state: saved networks have other dimensions (obs " + std::to_string(head[1]) +
                             ", act " + std::to_string(head[2]) + ")");
  }
  std::int64_t counters[4];
  binary::getArray(in, counters, 4);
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
  const auto& a = impl_->actor;
  for (std::size_t k = 0; k < a.w.size(); ++k) {
    archive.write("layers." + std::to_string(k) + ".weight", a.w[k][0].t().contiguous().clone());
    archive.write("layers." + std::to_string(k) + ".bias", a.b[k].reshape({-1}).clone());
  }
  // Serialized in memory, then written and renamed: the torch file writer reports a full disk
  // by throwing from its destructor (an abort), and a controller hot-swapping weights never
  // reads a half-written file.
  std::ostringstream bytes;
  archive.save_to(bytes);
  const std::string data = bytes.str();
  agsp::files::writeFileAtomically(path, data);
}

bool Td3::finite() const {
  return torch::isfinite(impl_->actor.flat).all().item<bool>() &&
         torch::isfinite(impl_->critic.flat).all().item<bool>() &&
         torch::isfinite(impl_->actor.target).all().item<bool>() &&
         torch::isfinite(impl_->critic.target).all().item<bool>();
}

std::vector<Td3::MatmulShape> Td3::matmulShapes(const Td3Config& c) {
  const auto a = dims(c.obs_dim, c.hidden, c.act_dim);
  const auto q = dims(c.obs_dim + c.act_dim * c.joint_legs, c.hidden, 1);
  const std::int64_t b = c.batch;
  std::vector<MatmulShape> out;
  // forward (B x in)(in x out); weight grad (in x B)(B x out); input grad (B x out)(out x in)
  auto fwd = [&](const std::vector<std::int64_t>& d, double n, std::int64_t rows = 0) {
    for (std::size_t k = 0; k + 1 < d.size(); ++k) out.push_back({rows ? rows : b, d[k], d[k + 1], n});
  };
  auto wgrad = [&](const std::vector<std::int64_t>& d, double n) {
    for (std::size_t k = 0; k + 1 < d.size(); ++k) out.push_back({d[k], b, d[k + 1], n});
  };
  auto igrad = [&](const std::vector<std::int64_t>& d, double n, bool first) {
    for (std::size_t k = first ? 0 : 1; k + 1 < d.size(); ++k) out.push_back({b, d[k + 1], d[k], n});
  };
  // Every update: target actor (on every leg's next obs with a joint critic), both target
  // critics, both critics, critic backward.
  fwd(a, 1, b * c.joint_legs);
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


}  // namespace agsp::learner
