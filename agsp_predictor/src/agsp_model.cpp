#include "agsp_predictor/agsp_model.h"

#include <dlfcn.h>

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "agsp_net.h"
#include "agsp_predictor/sequence.h"
#include "agsp_msgs/atomic_file.h"
#include "agsp_msgs/binary_io.h"

namespace agsp::predictor {
namespace {

using torch::Tensor;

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
  binary::put(out, n);
  out.write(bytes.data(), static_cast<std::streamsize>(n));
}

void readArchive(std::istream& in, torch::serialize::InputArchive& a) {
  std::uint64_t n = 0;
  binary::get(in, n);
  if (!in || n > (1ULL << 32)) throw std::runtime_error("AGSP state is corrupt");
  // A damaged length must not allocate (and zero) gigabytes before the read fails: where the
  // stream can tell, it is checked against the bytes that are left.
  const std::streampos here = in.tellg();
  if (here != std::streampos(-1)) {
    in.seekg(0, std::ios::end);
    const std::streampos end = in.tellg();
    in.seekg(here);
    if (end != std::streampos(-1) && n > static_cast<std::uint64_t>(end - here))
      throw std::runtime_error("AGSP state is truncated (an archive of " + std::to_string(n) +
                               " bytes, " + std::to_string(end - here) + " left)");
  }
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error("AGSP state is truncated");
  std::istringstream s(bytes);
  a.load_from(s);
}

using Shapes = std::vector<std::pair<std::string, std::vector<std::int64_t>>>;

// Every parameter's and buffer's name and shape, in the module's order.
Shapes shapesOf(torch::nn::Module& module) {
  Shapes out;
  for (const auto& p : module.named_parameters(true))
    out.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : module.named_buffers(true))
    out.emplace_back(b.key(), b.value().sizes().vec());
  return out;
}

// Module::load replaces each tensor with the stored one whatever its shape, so a file of another
// width or depth would load and then be indexed with this config's sizes: compare every shape.
void loadChecked(torch::nn::Module& module, torch::serialize::InputArchive& a,
                 const std::string& what) {
  const Shapes before = shapesOf(module);
  module.load(a);
  const Shapes after = shapesOf(module);
  const auto shape = [](const std::vector<std::int64_t>& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? "x" : "") + std::to_string(v[i]);
    return out.empty() ? std::string("scalar") : out;
  };
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (after[i].second != before[i].second) {
      throw std::runtime_error(what + ": '" + after[i].first + "' has shape " +
                               shape(after[i].second) + ", this config needs " +
                               shape(before[i].second));
    }
  }
  // A file written from diverged weights (or damaged in a float) would predict NaN on every
  // step: refuse it here, naming the tensor, not at the first prediction.
  for (const auto& p : module.named_parameters(true)) {
    if (!torch::isfinite(p.value()).all().item<bool>())
      throw std::runtime_error(what + ": '" + p.key() + "' holds non-finite values");
  }
}

// The converse: a stored tensor or module this network lacks (a file with more layers) would be
// ignored by Module::load. `skip` names top-level entries that are not the module's (norm.*).
void refuseExtra(torch::nn::Module& module, torch::serialize::InputArchive& a,
                 const std::string& prefix, const std::string& what, const std::string& skip = "") {
  const auto params = module.named_parameters(false);
  const auto buffers = module.named_buffers(false);
  const auto children = module.named_children();
  for (const std::string& key : a.keys()) {
    if (!skip.empty() && key.rfind(skip, 0) == 0) continue;
    if (params.contains(key) || buffers.contains(key)) continue;
    if (children.contains(key)) {
      torch::serialize::InputArchive sub;
      if (a.try_read(key, sub)) {
        refuseExtra(*children[key], sub, prefix + key + ".", what);
        continue;
      }
    }
    throw std::runtime_error(
        what + ": holds '" + prefix + key +
        "', which this config's network does not have (another depth or layout)");
  }
}

// Batch-1 inference (one prediction per control step) in plain C++ on weights copied out of
// the LibTorch modules: the same post-norm encoder math as torch::nn::TransformerEncoderLayer
// (ReLU, LayerNorm eps 1e-5, q scaled by 1/sqrt(head_dim)), without ~400 op dispatches and
// allocations per call. Weights are stored transposed ([in][out]) so every product is a chain
// of contiguous axpy's the compiler vectorizes.
struct FastForward {
  struct Layer {
    std::vector<float> in_t, in_b, out_t, out_b, l1_t, l1_b, l2_t, l2_b, n1_w, n1_b, n2_w, n2_b;
  };
  int F = 0, S = 0, D = 0, H = 0, FF = 0;
  float bound = 3.0f;
  std::vector<float> in_mean, in_std, out_mean, out_std, emb_t, emb_b, pos, head_t, head_b;
  std::vector<Layer> layers;
  std::vector<float> x, h, qkv, att, tmp, ff;  // activations

  static std::vector<float> flat(const Tensor& t) {
    Tensor c = t.detach().contiguous().to(torch::kFloat32);
    return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  }
  static std::vector<float> transposed(const Tensor& w) {
    return flat(w.detach().t());
  }  // [out, in] -> [in][out]

  void extract(torch::nn::Module& net, const AgspConfig& c, const Tensor& im, const Tensor& is,
               const Tensor& om, const Tensor& os) {
    F = c.token_dim, S = c.seq_len, D = c.d_model, H = c.heads, FF = c.expansion * c.d_model;
    bound = static_cast<float>(c.bound);
    const auto p = net.named_parameters(true);
    auto get = [&p](const std::string& n) {
      const Tensor* t = p.find(n);
      if (!t) throw std::logic_error("AGSP fast path: no parameter " + n);
      return *t;
    };
    in_mean = flat(im), in_std = flat(is), out_mean = flat(om), out_std = flat(os);
    emb_t = transposed(get("embed.weight")), emb_b = flat(get("embed.bias"));
    pos = flat(get("position"));
    head_t = transposed(get("head.weight")), head_b = flat(get("head.bias"));
    layers.resize(static_cast<std::size_t>(c.layers));
    for (int l = 0; l < c.layers; ++l) {
      const std::string q = "encoder.layers." + std::to_string(l) + ".";
      Layer& L = layers[static_cast<std::size_t>(l)];
      L.in_t = transposed(get(q + "self_attn.in_proj_weight")),
      L.in_b = flat(get(q + "self_attn.in_proj_bias"));
      L.out_t = transposed(get(q + "self_attn.out_proj.weight")),
      L.out_b = flat(get(q + "self_attn.out_proj.bias"));
      L.l1_t = transposed(get(q + "linear1.weight")), L.l1_b = flat(get(q + "linear1.bias"));
      L.l2_t = transposed(get(q + "linear2.weight")), L.l2_b = flat(get(q + "linear2.bias"));
      L.n1_w = flat(get(q + "norm1.weight")), L.n1_b = flat(get(q + "norm1.bias"));
      L.n2_w = flat(get(q + "norm2.weight")), L.n2_b = flat(get(q + "norm2.bias"));
    }
    x.resize(static_cast<std::size_t>(S) * F);
    h.resize(static_cast<std::size_t>(S) * D);
    qkv.resize(static_cast<std::size_t>(S) * 3 * D);
    att.resize(static_cast<std::size_t>(S) * D);
    tmp.resize(static_cast<std::size_t>(S) * D);
    ff.resize(static_cast<std::size_t>(S) * FF);
  }

  // y[r][0..out) = b + sum_i x[r][i] * wt[i][0..out), rows r in [0, rows).
  static void affine(const float* xin, int rows, int in, const float* wt, const float* b, int out,
                     float* y) {
    for (int r = 0; r < rows; ++r) {
      float* yr = y + static_cast<std::size_t>(r) * out;
      std::copy_n(b, out, yr);
      const float* xr = xin + static_cast<std::size_t>(r) * in;
      for (int i = 0; i < in; ++i) {
        const float xi = xr[i];
        const float* w = wt + static_cast<std::size_t>(i) * out;
        for (int o = 0; o < out; ++o) yr[o] += xi * w[o];
      }
    }
  }

  // h = LayerNorm(h + a) per row.
  void addNorm(float* hh, const float* a, const std::vector<float>& w,
               const std::vector<float>& b) const {
    for (int t = 0; t < S; ++t) {
      float* r = hh + static_cast<std::size_t>(t) * D;
      const float* ar = a + static_cast<std::size_t>(t) * D;
      double mean = 0.0, var = 0.0;
      for (int k = 0; k < D; ++k) r[k] += ar[k], mean += r[k];
      mean /= D;
      for (int k = 0; k < D; ++k) var += (r[k] - mean) * (r[k] - mean);
      const float inv = static_cast<float>(1.0 / std::sqrt(var / D + 1e-5));
      const float m = static_cast<float>(mean);
      for (int k = 0; k < D; ++k) r[k] = (r[k] - m) * inv * w[k] + b[k];
    }
  }

  void run(const float* window, float* out) {
    for (int t = 0; t < S; ++t) {
      for (int i = 0; i < F; ++i) x[t * F + i] = (window[t * F + i] - in_mean[i]) / in_std[i];
    }
    affine(x.data(), S, F, emb_t.data(), emb_b.data(), D, h.data());
    for (int k = 0; k < S * D; ++k) h[k] += pos[k];  // position is [S, 1, D]
    const int hd = D / H;
    const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
    float score[64];
    for (const Layer& L : layers) {
      affine(h.data(), S, D, L.in_t.data(), L.in_b.data(), 3 * D, qkv.data());
      for (int head = 0; head < H; ++head) {
        for (int t = 0; t < S; ++t) {
          const float* q = &qkv[static_cast<std::size_t>(t) * 3 * D + head * hd];
          float mx = -1e30f;
          for (int s2 = 0; s2 < S; ++s2) {
            const float* k = &qkv[static_cast<std::size_t>(s2) * 3 * D + D + head * hd];
            float dot = 0.0f;
            for (int j = 0; j < hd; ++j) dot += q[j] * scale * k[j];
            score[s2] = dot;
            mx = std::max(mx, dot);
          }
          float sum = 0.0f;
          for (int s2 = 0; s2 < S; ++s2) sum += (score[s2] = std::exp(score[s2] - mx));
          float* o = &att[static_cast<std::size_t>(t) * D + head * hd];
          std::fill_n(o, hd, 0.0f);
          for (int s2 = 0; s2 < S; ++s2) {
            const float pr = score[s2] / sum;
            const float* v = &qkv[static_cast<std::size_t>(s2) * 3 * D + 2 * D + head * hd];
            for (int j = 0; j < hd; ++j) o[j] += pr * v[j];
          }
        }
      }
      affine(att.data(), S, D, L.out_t.data(), L.out_b.data(), D, tmp.data());
      addNorm(h.data(), tmp.data(), L.n1_w, L.n1_b);
      affine(h.data(), S, D, L.l1_t.data(), L.l1_b.data(), FF, ff.data());
      for (auto& v : ff) v = std::max(v, 0.0f);
      affine(ff.data(), S, FF, L.l2_t.data(), L.l2_b.data(), D, tmp.data());
      addNorm(h.data(), tmp.data(), L.n2_w, L.n2_b);
    }
    float y[3];
    affine(&h[static_cast<std::size_t>(S - 1) * D], 1, D, head_t.data(), head_b.data(), 3, y);
    for (int k = 0; k < 3; ++k) {
      const float v = std::tanh(y[k]) * bound * out_std[k] + out_mean[k];
      out[k] = std::clamp(v, -bound, bound);
    }
  }
};

}  // namespace

struct AgspModel::Impl {
  AgspConfig cfg;
  AgspNet net{nullptr};
  AgspNet avg{nullptr};  // Polyak average of net's weights (cfg.ema > 0), the one that predicts
  Critic critic{nullptr};
  std::unique_ptr<torch::optim::Adam> opt, critic_opt;
  std::unique_ptr<EncoderBackprop> backprop;  // supervised gradients without autograd
  Tensor in_mean, in_std, out_mean, out_std;  // normalization buffers
  std::int64_t updates = 0;
  torch::Generator gen;
  // Batch-1 inference copy of the weights, refreshed on the first prediction after a change.
  mutable std::mutex fast_mutex;
  mutable FastForward fast;
  mutable bool fast_stale = true;

  explicit Impl(const AgspConfig& c) : cfg(c) {
    if (c.token_dim < 1 || c.seq_len < 1 || c.layers < 1 || c.heads < 1 ||
        c.d_model % c.heads != 0 || c.expansion < 1 || !(c.bound > 0) || c.batch < 1) {
      throw std::invalid_argument(
          "AgspConfig: token_dim, seq_len, layers, heads >= 1, d_model divisible by heads, bound > "
          "0");
    }
    if (c.objective != "supervised" && c.objective != "rl") {
      throw std::invalid_argument("AGSP objective must be supervised|rl, got '" + c.objective +
                                  "'");
    }
    if (!(c.ema >= 0.0 && c.ema < 1.0)) {
      throw std::invalid_argument("AGSP ema must be in [0, 1) (0 = off), got " +
                                  std::to_string(c.ema));
    }
    torch::manual_seed(c.seed);
    net = AgspNet(c);
    if (c.ema > 0.0) {
      avg = AgspNet(c);
      copyWeights(net, avg);
    }
    opt = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(c.lr));
    backprop = std::make_unique<EncoderBackprop>(net, c);
    critic = Critic(c.seq_len * c.token_dim);
    critic_opt =
        std::make_unique<torch::optim::Adam>(critic->parameters(), torch::optim::AdamOptions(c.lr));
    in_mean = torch::zeros({c.token_dim});
    in_std = torch::ones({c.token_dim});
    out_mean = torch::zeros({3});
    out_std = torch::ones({3});
    gen = torch::make_generator<torch::CPUGeneratorImpl>(c.seed + 17);
  }

  static void copyWeights(const AgspNet& from, AgspNet& to) {
    torch::NoGradGuard ng;
    const auto src = from->parameters(), dst = to->parameters();
    for (std::size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
  }

  void averageWeights() {
    if (!avg) return;
    // The warm-up keeps the average from holding on to the random initialization.
    const double n = static_cast<double>(updates);
    const double d = std::min(cfg.ema, (1.0 + n) / (10.0 + n));
    torch::NoGradGuard ng;
    const auto src = net->parameters(), dst = avg->parameters();
    for (std::size_t i = 0; i < src.size(); ++i) dst[i].lerp_(src[i], 1.0 - d);
  }

  /// The weights that predict and are exported.
  AgspNet inference() const { return avg ? avg : net; }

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
  if (tokens.dim() != m.cfg.token_dim || targets.dim() != 3)
    throw std::invalid_argument("AGSP normalization: wrong dims");
  auto copy = [](const std::vector<float>& v, Tensor& t) {
    std::memcpy(t.data_ptr<float>(), v.data(), sizeof(float) * v.size());
  };
  copy(tokens.mean(), m.in_mean);
  copy(tokens.stddev(), m.in_std);
  copy(targets.mean(), m.out_mean);
  copy(targets.stddev(), m.out_std);
  std::lock_guard<std::mutex> lock(m.fast_mutex);
  m.fast_stale = true;
}

void AgspModel::predict(const float* windows, int rows, float* out) const {
  auto& m = *impl_;
  if (m.cfg.seq_len > 64) {  // beyond the plain copy's fixed buffers: the reference forward
    referencePredict(windows, rows, out);
    return;
  }
  std::lock_guard<std::mutex> lock(m.fast_mutex);
  if (m.fast_stale) {
    c10::InferenceMode guard;
    m.fast.extract(*m.inference(), m.cfg, m.in_mean, m.in_std, m.out_mean, m.out_std);
    m.fast_stale = false;
  }
  const std::size_t window = static_cast<std::size_t>(m.cfg.seq_len) * m.cfg.token_dim;
  for (int r = 0; r < rows; ++r) m.fast.run(windows + r * window, out + 3 * r);
}

void AgspModel::referencePredict(const float* windows, int rows, float* out) const {
  auto& m = *impl_;
  c10::InferenceMode guard;
  Tensor p = (m.inference()->forward(m.normalize(windows, rows)) * m.out_std + m.out_mean)
                 .clamp(-m.cfg.bound, m.cfg.bound);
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
    // The hand-written pass (equal to LibTorch autograd to float rounding: test_agsp_net).
    Tensor xc = x.contiguous(), tc = tn.contiguous();
    l.loss = m.backprop->lossAndGradients(xc.data_ptr<float>(), tc.data_ptr<float>(), rows);
    fusedAdamStep(*m.opt);
  } else {
    // Critic: regress the reward of explored predictions; reward = -normalized error (raw units).
    Tensor explored;
    {
      torch::NoGradGuard ng;
      explored = (m.net->forward(x) + torch::randn({rows, 3}, m.gen) * m.cfg.rl_noise)
                     .clamp(-m.cfg.bound, m.cfg.bound);
      Tensor raw = explored * m.out_std + m.out_mean;
      Tensor reward =
          -((raw - t).abs().sum(1, true) / t.abs().sum(1, true).clamp_min(1e-3)).clamp_max(10.0);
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
  m.averageWeights();
  ++m.updates;
  std::lock_guard<std::mutex> lock(m.fast_mutex);
  m.fast_stale = true;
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
  if (m.avg) {  // only then, so checkpoints of models without averaging keep their format
    torch::serialize::OutputArchive v;
    m.avg->save(v);
    writeArchive(out, v);
  }
  for (const Tensor* t : {&m.in_mean, &m.in_std, &m.out_mean, &m.out_std}) {
    binary::putArray(out, t->data_ptr<float>(), static_cast<std::size_t>(t->numel()));
  }
  binary::put(out, m.updates);
  const Tensor g = m.gen.get_state();
  const std::uint64_t n = g.numel();
  binary::put(out, n);
  binary::putArray(out, g.data_ptr<std::uint8_t>(), n);
}

void AgspModel::load(std::istream& in) {
  auto& m = *impl_;
  torch::serialize::InputArchive a, c, o, co;
  readArchive(in, a);
  readArchive(in, c);
  readArchive(in, o);
  readArchive(in, co);
  loadChecked(*m.net, a, "AGSP state (predictor)");
  loadChecked(*m.critic, c, "AGSP state (critic)");
  m.opt->load(o);
  m.critic_opt->load(co);
  if (m.avg) {
    torch::serialize::InputArchive v;
    readArchive(in, v);
    loadChecked(*m.avg, v, "AGSP state (averaged predictor)");
  }
  for (Tensor* t : {&m.in_mean, &m.in_std, &m.out_mean, &m.out_std}) {
    binary::getArray(in, t->data_ptr<float>(), static_cast<std::size_t>(t->numel()));
  }
  binary::get(in, m.updates);
  std::uint64_t n = 0;
  binary::get(in, n);
  if (!in || n > 100000) throw std::runtime_error("AGSP state is corrupt (generator)");
  Tensor g = torch::empty({static_cast<std::int64_t>(n)}, torch::kUInt8);
  binary::getArray(in, g.data_ptr<std::uint8_t>(), n);
  if (!in) throw std::runtime_error("AGSP state is truncated");
  m.gen.set_state(g);
  std::lock_guard<std::mutex> lock(m.fast_mutex);
  m.fast_stale = true;
}

std::string AgspModel::exportToBytes() const {
  auto& m = *impl_;
  torch::serialize::OutputArchive a;
  m.inference()->save(a);  // the averaged weights when averaging: the ones that predict
  a.write("norm.in_mean", m.in_mean);
  a.write("norm.in_std", m.in_std);
  a.write("norm.out_mean", m.out_mean);
  a.write("norm.out_std", m.out_std);
  // Serialized in memory: the torch file writer reports a full disk by throwing from its
  // destructor, which aborts the process; the caller writes the bytes and reports the error.
  std::ostringstream out;
  a.save_to(out);
  return out.str();
}

void AgspModel::exportTo(const std::string& path) const {
  const std::string bytes = exportToBytes();
  agsp::files::writeFileAtomically(path, bytes);
}

void AgspModel::importFrom(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("AGSP weights '" + path + "' do not exist or are unreadable");
  importFromBytes(
      std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), path);
}

void AgspModel::importFromBytes(const std::string& bytes, const std::string& path) {
  auto& m = *impl_;
  torch::serialize::InputArchive a;
  try {
    a.load_from(bytes.data(), bytes.size());
    loadChecked(*m.net, a, "AGSP weights '" + path + "'");
    refuseExtra(*m.net, a, "", "AGSP weights '" + path + "'", "norm.");
    if (m.avg) Impl::copyWeights(m.net, m.avg);
  } catch (const c10::Error& e) {
    throw std::runtime_error(
        "AGSP weights '" + path +
        "' do not match the config or are corrupt: " + e.what_without_backtrace());
  }
  struct Stat {
    const char* name;
    Tensor* t;
    bool positive;  // a standard deviation: divided by
  };
  for (const Stat& st :
       {Stat{"norm.in_mean", &m.in_mean, false}, Stat{"norm.in_std", &m.in_std, true},
        Stat{"norm.out_mean", &m.out_mean, false}, Stat{"norm.out_std", &m.out_std, true}}) {
    Tensor v;
    if (!a.try_read(st.name, v) || v.numel() != st.t->numel())
      throw std::runtime_error("AGSP weights '" + path + "' lack " + st.name);
    v = v.to(torch::kFloat32).contiguous();
    const float* d = v.data_ptr<float>();
    for (std::int64_t i = 0; i < v.numel(); ++i) {
      if (!std::isfinite(d[i]) || (st.positive && d[i] <= 0.0f))
        throw std::runtime_error("AGSP weights '" + path + "': " + st.name + " holds " +
                                 std::to_string(d[i]) +
                                 (st.positive ? " (needs finite > 0)" : " (needs finite)"));
    }
    st.t->copy_(v.view_as(*st.t));
  }
  std::lock_guard<std::mutex> lock(m.fast_mutex);
  m.fast_stale = true;
}

void useSingleThread() {
  at::set_num_threads(1);
  // OpenBLAS keeps a pool of its own (OPENBLAS_NUM_THREADS, all cores when unset): its threaded
  // kernels round differently, so without this a run's numbers depended on the environment
  // (scripts/env.sh sets 1, a bare shell did not), and its threads oversubscribe the cores.
  // Looked up at run time: the BLAS behind LibTorch may be another one. The setting is process
  // wide: it is changed only when it differs, so the predictor's training thread (which calls
  // this for its own LibTorch setting) never rewrites it while the main thread is in a BLAS call.
  using GetThreads = int (*)();
  using SetThreads = void (*)(int);
  const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  const auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (get && set && get() != 1) set(1);
}

}  // namespace agsp::predictor
