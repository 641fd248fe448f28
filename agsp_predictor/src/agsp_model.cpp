#include "agsp_predictor/agsp_model.h"

#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "agsp_predictor/sequence.h"

namespace agsp::predictor {
namespace {

using torch::Tensor;

struct AgspNetImpl : torch::nn::Module {
  AgspNetImpl(const AgspConfig& c)
      : embed(register_module("embed", torch::nn::Linear(c.token_dim, c.d_model))),
        encoder(register_module(
            "encoder", torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(
                                                         torch::nn::TransformerEncoderLayerOptions(c.d_model, c.heads)
                                                             .dim_feedforward(c.expansion * c.d_model)
                                                             .dropout(0.0),
                                                         c.layers)))),
        head(register_module("head", torch::nn::Linear(c.d_model, 3))),
        bound(c.bound) {
    position = register_parameter("position", torch::randn({c.seq_len, 1, c.d_model}) * 0.02);
  }
  // x: [B, S, F] normalized -> [B, 3] normalized prediction in [-bound, bound]
  Tensor forward(const Tensor& x) {
    Tensor h = embed->forward(x.transpose(0, 1)) + position;  // [S, B, d]
    h = encoder->forward(h);
    return torch::tanh(head->forward(h[h.size(0) - 1])) * bound;
  }
  torch::nn::Linear embed;
  torch::nn::TransformerEncoder encoder;
  torch::nn::Linear head;
  Tensor position;
  double bound;
};
TORCH_MODULE(AgspNet);

// Critic of the rl objective: Q(window, prediction).
struct CriticImpl : torch::nn::Module {
  CriticImpl(int in)
      : l1(register_module("l1", torch::nn::Linear(in + 3, 256))),
        l2(register_module("l2", torch::nn::Linear(256, 256))),
        l3(register_module("l3", torch::nn::Linear(256, 1))) {}
  Tensor forward(const Tensor& w, const Tensor& p) {
    Tensor h = torch::relu(l1->forward(torch::cat({w.flatten(1), p}, 1)));
    return l3->forward(torch::relu(l2->forward(h)));
  }
  torch::nn::Linear l1, l2, l3;
};
TORCH_MODULE(Critic);

void writeArchive(std::ostream& out, torch::serialize::OutputArchive& a) {
  std::ostringstream s;
  a.save_to(s);
  const std::string bytes = s.str();
  const std::uint64_t n = bytes.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}

void readArchive(std::istream& in, torch::serialize::InputArchive& a) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n > (1ULL << 32)) throw std::runtime_error("AGSP state is corrupt");
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error("AGSP state is truncated");
  std::istringstream s(bytes);
  a.load_from(s);
}

}  // namespace

struct AgspModel::Impl {
  AgspConfig cfg;
  AgspNet net{nullptr};
  Critic critic{nullptr};
  std::unique_ptr<torch::optim::Adam> opt, critic_opt;
  Tensor in_mean, in_std, out_mean, out_std;  // normalization buffers
  std::int64_t updates = 0;
  torch::Generator gen;

  explicit Impl(const AgspConfig& c) : cfg(c) {
    if (c.token_dim < 1 || c.seq_len < 1 || c.layers < 1 || c.heads < 1 || c.d_model % c.heads != 0 ||
        c.expansion < 1 || !(c.bound > 0) || c.batch < 1) {
      throw std::invalid_argument("AgspConfig: token_dim, seq_len, layers, heads >= 1, d_model divisible by heads, bound > 0");
    }
    if (c.objective != "supervised" && c.objective != "rl") {
      throw std::invalid_argument("AGSP objective must be supervised|rl, got '" + c.objective + "'");
    }
    torch::manual_seed(c.seed);
    net = AgspNet(c);
    opt = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(c.lr));
    critic = Critic(c.seq_len * c.token_dim);
    critic_opt = std::make_unique<torch::optim::Adam>(critic->parameters(), torch::optim::AdamOptions(c.lr));
    in_mean = torch::zeros({c.token_dim});
    in_std = torch::ones({c.token_dim});
    out_mean = torch::zeros({3});
    out_std = torch::ones({3});
    gen = torch::make_generator<torch::CPUGeneratorImpl>(c.seed + 17);
  }

  Tensor normalize(const float* windows, int rows) const {
    Tensor x = torch::from_blob(const_cast<float*>(windows), {rows, cfg.seq_len, cfg.token_dim});
    return (x - in_mean) / in_std;
  }
};

AgspModel::AgspModel(const AgspConfig& config) : impl_(std::make_unique<Impl>(config)) {}
AgspModel::~AgspModel() = default;
const AgspConfig& AgspModel::config() const { return impl_->cfg; }
std::int64_t AgspModel::updates() const { return impl_->updates; }

void AgspModel::setNormalization(const RunningStats& tokens, const RunningStats& targets) {
  auto& m = *impl_;
  if (tokens.dim() != m.cfg.token_dim || targets.dim() != 3) throw std::invalid_argument("AGSP normalization: wrong dims");
  auto copy = [](const std::vector<float>& v, Tensor& t) { std::memcpy(t.data_ptr<float>(), v.data(), sizeof(float) * v.size()); };
  copy(tokens.mean(), m.in_mean);
  copy(tokens.stddev(), m.in_std);
  copy(targets.mean(), m.out_mean);
  copy(targets.stddev(), m.out_std);
}

void AgspModel::predict(const float* windows, int rows, float* out) const {
  auto& m = *impl_;
  c10::InferenceMode guard;
  Tensor p = (m.net->forward(m.normalize(windows, rows)) * m.out_std + m.out_mean).clamp(-m.cfg.bound, m.cfg.bound);
  p = p.contiguous();
  std::memcpy(out, p.data_ptr<float>(), sizeof(float) * rows * 3);
}

AgspLosses AgspModel::update(const float* windows, const float* targets, int rows) {
  auto& m = *impl_;
  AgspLosses l;
  Tensor x = m.normalize(windows, rows);
  Tensor t = torch::from_blob(const_cast<float*>(targets), {rows, 3});
  Tensor tn = (t - m.out_mean) / m.out_std;
  if (m.cfg.objective == "supervised") {
    Tensor loss = torch::mse_loss(m.net->forward(x), tn);
    m.opt->zero_grad();
    loss.backward();
    m.opt->step();
    l.loss = loss.item<double>();
  } else {
    // Critic: regress the reward of explored predictions; reward = -normalized error (raw units).
    Tensor explored;
    {
      torch::NoGradGuard ng;
      explored = (m.net->forward(x) + torch::randn({rows, 3}, m.gen) * m.cfg.rl_noise).clamp(-m.cfg.bound, m.cfg.bound);
      Tensor raw = explored * m.out_std + m.out_mean;
      Tensor reward = -((raw - t).abs().sum(1, true) / t.abs().sum(1, true).clamp_min(1e-3)).clamp_max(10.0);
      l.mean_reward = reward.mean().item<double>();
      explored = explored.detach();
      t = reward;
    }
    Tensor closs = torch::mse_loss(m.critic->forward(x, explored), t);
    m.critic_opt->zero_grad();
    closs.backward();
    m.critic_opt->step();
    // Actor: maximize Q(window, predictor(window)); critic weights are not updated here.
    Tensor aloss = -m.critic->forward(x, m.net->forward(x)).mean();
    m.opt->zero_grad();
    aloss.backward();
    m.opt->step();
    l.loss = aloss.item<double>();
    l.critic_loss = closs.item<double>();
  }
  ++m.updates;
  return l;
}

void AgspModel::save(std::ostream& out) const {
  auto& m = *impl_;
  torch::serialize::OutputArchive a;
  m.net->save(a);
  torch::serialize::OutputArchive c;
  m.critic->save(c);
  torch::serialize::OutputArchive o, co;
  m.opt->save(o);
  m.critic_opt->save(co);
  for (auto* ar : {&a, &c, &o, &co}) writeArchive(out, *ar);
  for (const Tensor* t : {&m.in_mean, &m.in_std, &m.out_mean, &m.out_std}) {
    out.write(reinterpret_cast<const char*>(t->data_ptr<float>()), static_cast<std::streamsize>(sizeof(float) * t->numel()));
  }
  out.write(reinterpret_cast<const char*>(&m.updates), sizeof(m.updates));
  const Tensor g = m.gen.get_state();
  const std::uint64_t n = g.numel();
  out.write(reinterpret_cast<const char*>(&n), sizeof(n));
  out.write(reinterpret_cast<const char*>(g.data_ptr<std::uint8_t>()), static_cast<std::streamsize>(n));
}

void AgspModel::load(std::istream& in) {
  auto& m = *impl_;
  torch::serialize::InputArchive a, c, o, co;
  readArchive(in, a);
  readArchive(in, c);
  readArchive(in, o);
  readArchive(in, co);
  m.net->load(a);
  m.critic->load(c);
  m.opt->load(o);
  m.critic_opt->load(co);
  for (Tensor* t : {&m.in_mean, &m.in_std, &m.out_mean, &m.out_std}) {
    in.read(reinterpret_cast<char*>(t->data_ptr<float>()), static_cast<std::streamsize>(sizeof(float) * t->numel()));
  }
  in.read(reinterpret_cast<char*>(&m.updates), sizeof(m.updates));
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!in || n > 100000) throw std::runtime_error("AGSP state is corrupt (generator)");
  Tensor g = torch::empty({static_cast<std::int64_t>(n)}, torch::kUInt8);
  in.read(reinterpret_cast<char*>(g.data_ptr<std::uint8_t>()), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error("AGSP state is truncated");
  m.gen.set_state(g);
}

void AgspModel::exportTo(const std::string& path) const {
  auto& m = *impl_;
  torch::serialize::OutputArchive a;
  m.net->save(a);
  a.write("norm.in_mean", m.in_mean);
  a.write("norm.in_std", m.in_std);
  a.write("norm.out_mean", m.out_mean);
  a.write("norm.out_std", m.out_std);
  const std::string tmp = path + ".tmp";
  a.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

void AgspModel::importFrom(const std::string& path) {
  auto& m = *impl_;
  torch::serialize::InputArchive a;
  try {
    a.load_from(path);
    m.net->load(a);
  } catch (const c10::Error& e) {
    throw std::runtime_error("AGSP weights '" + path + "' do not match the config or are corrupt: " +
                             e.what_without_backtrace());
  }
  for (auto [name, t] : {std::pair{"norm.in_mean", &m.in_mean}, {"norm.in_std", &m.in_std},
                         {"norm.out_mean", &m.out_mean}, {"norm.out_std", &m.out_std}}) {
    Tensor v;
    if (!a.try_read(name, v) || v.numel() != t->numel()) throw std::runtime_error("AGSP weights '" + path + "' lack " + name);
    t->copy_(v);
  }
}

}  // namespace agsp::predictor
