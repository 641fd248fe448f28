#include "agsp_net.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace agsp::predictor {

using torch::Tensor;

AgspNetImpl::AgspNetImpl(const AgspConfig& c)
    : embed(register_module("embed", torch::nn::Linear(c.token_dim, c.d_model))),
      encoder(register_module("encoder",
                              torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(
                                  torch::nn::TransformerEncoderLayerOptions(c.d_model, c.heads)
                                      .dim_feedforward(c.expansion * c.d_model)
                                      .dropout(0.0),
                                  c.layers)))),
      head(register_module("head", torch::nn::Linear(c.d_model, 3))),
      bound(c.bound) {
  position = register_parameter("position", torch::randn({c.seq_len, 1, c.d_model}) * 0.02);
}

Tensor AgspNetImpl::forward(const Tensor& x) {
  Tensor h = embed->forward(x.transpose(0, 1)) + position;  // [S, B, d]
  h = encoder->forward(h);
  return torch::tanh(head->forward(h[h.size(0) - 1])) * bound;
}

namespace {

float* ptr(const Tensor& t) { return t.data_ptr<float>(); }

// LayerNorm over the last dim of rows x D (eps 1e-5 as torch): keeps xhat and 1/std.
void layerNorm(const float* r, int rows, int D, const float* w, const float* b, float* xhat,
               float* rstd, float* out) {
  for (int n = 0; n < rows; ++n) {
    const float* x = r + static_cast<std::size_t>(n) * D;
    double mean = 0.0, var = 0.0;
    for (int k = 0; k < D; ++k) mean += x[k];
    mean /= D;
    for (int k = 0; k < D; ++k) var += (x[k] - mean) * (x[k] - mean);
    const float inv = static_cast<float>(1.0 / std::sqrt(var / D + 1e-5));
    rstd[n] = inv;
    float* xh = xhat + static_cast<std::size_t>(n) * D;
    float* o = out + static_cast<std::size_t>(n) * D;
    for (int k = 0; k < D; ++k) {
      xh[k] = (x[k] - static_cast<float>(mean)) * inv;
      o[k] = xh[k] * w[k] + b[k];
    }
  }
}

// dy -> dx of LayerNorm (in place: d holds dy on entry, dx on exit); writes gw, gb.
void layerNormBackward(float* d, int rows, int D, const float* xhat, const float* rstd,
                       const float* w, float* gw, float* gb) {
  std::fill_n(gw, D, 0.0f);
  std::fill_n(gb, D, 0.0f);
  for (int n = 0; n < rows; ++n) {
    float* dy = d + static_cast<std::size_t>(n) * D;
    const float* xh = xhat + static_cast<std::size_t>(n) * D;
    float m1 = 0.0f, m2 = 0.0f;
    for (int k = 0; k < D; ++k) {
      gw[k] += dy[k] * xh[k];
      gb[k] += dy[k];
      const float dxh = dy[k] * w[k];
      m1 += dxh;
      m2 += dxh * xh[k];
    }
    m1 /= static_cast<float>(D);
    m2 /= static_cast<float>(D);
    for (int k = 0; k < D; ++k) dy[k] = rstd[n] * (dy[k] * w[k] - m1 - xh[k] * m2);
  }
}

// g[k] = sum over rows of d[n][k].
void columnSum(const float* d, int rows, int cols, float* g) {
  std::fill_n(g, cols, 0.0f);
  for (int n = 0; n < rows; ++n) {
    const float* r = d + static_cast<std::size_t>(n) * cols;
    for (int k = 0; k < cols; ++k) g[k] += r[k];
  }
}

// Backward of y = x W^T + b for d = dy: writes gw = d^T x, gb = column sums of d, dx = d W.
void linearBackward(const Tensor& d, const Tensor& x, const Tensor& w, Tensor& gw, Tensor& gb,
                    Tensor& dx) {
  at::mm_out(gw, d.t(), x);
  columnSum(ptr(d), static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), ptr(gb));
  at::mm_out(dx, d, w);
}

}  // namespace

Tensor& EncoderBackprop::grad(Tensor& p) {
  Tensor& g = p.mutable_grad();
  if (!g.defined()) g = torch::zeros_like(p);  // optimizers may reset grads to undefined
  return g;
}

EncoderBackprop::EncoderBackprop(AgspNet net, const AgspConfig& c)
    : net_(std::move(net)),
      F_(c.token_dim),
      S_(c.seq_len),
      D_(c.d_model),
      H_(c.heads),
      FF_(c.expansion * c.d_model),
      bound_(static_cast<float>(c.bound)) {
  // Tensor handles (not data pointers): Module::load replaces a parameter's storage in place.
  const auto p = net_->named_parameters(true);
  auto get = [&p](const std::string& n) {
    const Tensor* t = p.find(n);
    if (!t) throw std::logic_error("AGSP backprop: no parameter " + n);
    return *t;
  };
  emb_w_ = get("embed.weight"), emb_b_ = get("embed.bias"), pos_ = get("position");
  head_w_ = get("head.weight"), head_b_ = get("head.bias");
  for (int l = 0; l < c.layers; ++l) {
    const std::string q = "encoder.layers." + std::to_string(l) + ".";
    layers_.push_back({get(q + "self_attn.in_proj_weight"), get(q + "self_attn.in_proj_bias"),
                       get(q + "self_attn.out_proj.weight"), get(q + "self_attn.out_proj.bias"),
                       get(q + "linear1.weight"), get(q + "linear1.bias"),
                       get(q + "linear2.weight"), get(q + "linear2.bias"), get(q + "norm1.weight"),
                       get(q + "norm1.bias"), get(q + "norm2.weight"), get(q + "norm2.bias")});
  }
  // The pass reproduces this exact architecture; anything else must fail loudly.
  if (S_ > 64 || static_cast<int>(p.size()) != 5 + 12 * c.layers)
    throw std::logic_error("AGSP backprop: unexpected network layout");
}

void EncoderBackprop::resize(int rows) {
  if (rows == rows_) return;
  rows_ = rows;
  const std::int64_t N = static_cast<std::int64_t>(rows) * S_;
  auto mk = [](std::initializer_list<std::int64_t> s) { return torch::empty(s); };
  acts_.assign(layers_.size(), Acts{});
  for (Acts& a : acts_) {
    a.h_in = mk({N, D_}), a.qkv = mk({N, 3 * D_}), a.p = mk({rows, H_, S_, S_});
    a.att = mk({N, D_}), a.xhat1 = mk({N, D_}), a.rstd1 = mk({N}), a.h1 = mk({N, D_});
    a.f = mk({N, FF_}), a.xhat2 = mk({N, D_}), a.rstd2 = mk({N});
  }
  x_ = mk({N, F_}), h_out_ = mk({N, D_}), tmp_ = mk({N, D_}), dh_ = mk({N, D_});
  dr_ = mk({N, D_}), df_ = mk({N, FF_}), datt_ = mk({N, D_}), dqkv_ = mk({N, 3 * D_});
  y_ = mk({rows, 3}), z_ = mk({rows, 3});
}

double EncoderBackprop::lossAndGradients(const float* x, const float* tn, int rows) {
  torch::NoGradGuard no_grad;
  resize(rows);
  const int N = rows * S_, D = D_, S = S_, H = H_, hd = D_ / H_, FF = FF_;
  const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
  std::copy_n(x, static_cast<std::size_t>(N) * F_, ptr(x_));

  // ---- forward (rows are (batch, step) pairs, row n = b * S + s) ----
  Tensor h = acts_.empty() ? h_out_ : acts_[0].h_in;
  at::addmm_out(h, emb_b_, x_, emb_w_.t());
  {
    float* hp = ptr(h);
    const float* pos = ptr(pos_);
    for (int n = 0; n < N; ++n)
      for (int k = 0; k < D; ++k) hp[n * D + k] += pos[(n % S) * D + k];
  }
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& L = layers_[l];
    Acts& A = acts_[l];
    Tensor h_next = l + 1 < layers_.size() ? acts_[l + 1].h_in : h_out_;
    at::addmm_out(A.qkv, L.in_b, A.h_in, L.in_w.t());
    const float* qkv = ptr(A.qkv);
    float* pp = ptr(A.p);
    float* att = ptr(A.att);
    for (int b = 0; b < rows; ++b) {
      for (int hh = 0; hh < H; ++hh) {
        for (int t = 0; t < S; ++t) {
          const float* q = qkv + static_cast<std::size_t>(b * S + t) * 3 * D + hh * hd;
          float* pr = pp + ((static_cast<std::size_t>(b) * H + hh) * S + t) * S;
          float mx = -1e30f;
          for (int s = 0; s < S; ++s) {
            const float* k = qkv + static_cast<std::size_t>(b * S + s) * 3 * D + D + hh * hd;
            float dot = 0.0f;
            for (int j = 0; j < hd; ++j) dot += q[j] * k[j];
            pr[s] = dot * scale;
            mx = std::max(mx, pr[s]);
          }
          float sum = 0.0f;
          for (int s = 0; s < S; ++s) sum += (pr[s] = std::exp(pr[s] - mx));
          float* o = att + static_cast<std::size_t>(b * S + t) * D + hh * hd;
          std::fill_n(o, hd, 0.0f);
          for (int s = 0; s < S; ++s) {
            pr[s] /= sum;
            const float* v = qkv + static_cast<std::size_t>(b * S + s) * 3 * D + 2 * D + hh * hd;
            for (int j = 0; j < hd; ++j) o[j] += pr[s] * v[j];
          }
        }
      }
    }
    at::addmm_out(tmp_, L.out_b, A.att, L.out_w.t());
    tmp_.add_(A.h_in);  // residual
    layerNorm(ptr(tmp_), N, D, ptr(L.n1_w), ptr(L.n1_b), ptr(A.xhat1), ptr(A.rstd1), ptr(A.h1));
    at::addmm_out(A.f, L.l1_b, A.h1, L.l1_w.t());
    A.f.clamp_min_(0.0);  // ReLU
    at::addmm_out(tmp_, L.l2_b, A.f, L.l2_w.t());
    tmp_.add_(A.h1);
    layerNorm(ptr(tmp_), N, D, ptr(L.n2_w), ptr(L.n2_b), ptr(A.xhat2), ptr(A.rstd2), ptr(h_next));
  }
  // head on the last step of each window; mse: loss = mean over rows x 3 of (y - tn)^2;
  // normalized: mean over rows of sum_k std_k |y_k - tn_k| / max(sum_k |t_k|, floor), t raw.
  const float* hl = ptr(h_out_);
  const float* hw = ptr(head_w_);
  const float* hb = ptr(head_b_);
  float* y = ptr(y_);
  float* dz = ptr(z_);
  double loss = 0.0;
  const float inv_count = 1.0f / static_cast<float>(rows * 3);
  for (int b = 0; b < rows; ++b) {
    const float* r = hl + static_cast<std::size_t>(b * S + S - 1) * D;
    for (int k = 0; k < 3; ++k) {
      float zk = hb[k];
      for (int j = 0; j < D; ++j) zk += hw[k * D + j] * r[j];
      const float th = std::tanh(zk);
      y[b * 3 + k] = bound_ * th;
      const float e = y[b * 3 + k] - tn[b * 3 + k];
      loss += static_cast<double>(e) * e;
      const float de = 2.0f * e * inv_count;
      dz[b * 3 + k] = de * bound_ * (1.0f - th * th);
    }
  }
  loss /= rows * 3;

  // ---- backward ----
  {
    float* gw = ptr(grad(head_w_));
    float* gb = ptr(grad(head_b_));
    std::fill_n(gw, 3 * D, 0.0f);
    std::fill_n(gb, 3, 0.0f);
    dh_.zero_();
    float* dh = ptr(dh_);
    for (int b = 0; b < rows; ++b) {
      const float* r = hl + static_cast<std::size_t>(b * S + S - 1) * D;
      float* d = dh + static_cast<std::size_t>(b * S + S - 1) * D;
      for (int k = 0; k < 3; ++k) {
        const float g = dz[b * 3 + k];
        gb[k] += g;
        for (int j = 0; j < D; ++j) gw[k * D + j] += g * r[j], d[j] += g * hw[k * D + j];
      }
    }
  }
  for (std::size_t li = layers_.size(); li-- > 0;) {
    Layer& L = layers_[li];
    Acts& A = acts_[li];
    // dh_ holds d(layer output). LayerNorm 2 -> d(h1 + ff) in dh_.
    layerNormBackward(ptr(dh_), N, D, ptr(A.xhat2), ptr(A.rstd2), ptr(L.n2_w), ptr(grad(L.n2_w)),
                      ptr(grad(L.n2_b)));
    linearBackward(dh_, A.f, L.l2_w, grad(L.l2_w), grad(L.l2_b), df_);
    {
      float* df = ptr(df_);
      const float* f = ptr(A.f);
      // ReLU; branch-free (signs are random: a branch here cost more than all the loops).
      for (int i = 0; i < N * FF; ++i) df[i] = f[i] > 0.0f ? df[i] : 0.0f;
    }
    linearBackward(df_, A.h1, L.l1_w, grad(L.l1_w), grad(L.l1_b), dr_);
    dr_.add_(dh_);  // d(h1) = residual + feed-forward
    layerNormBackward(ptr(dr_), N, D, ptr(A.xhat1), ptr(A.rstd1), ptr(L.n1_w), ptr(grad(L.n1_w)),
                      ptr(grad(L.n1_b)));
    // dr_ = d(h_in + attention output)
    linearBackward(dr_, A.att, L.out_w, grad(L.out_w), grad(L.out_b), datt_);
    {
      const float* qkv = ptr(A.qkv);
      const float* pp = ptr(A.p);
      const float* datt = ptr(datt_);
      dqkv_.zero_();
      float* dqkv = ptr(dqkv_);
      float dp[64];
      for (int b = 0; b < rows; ++b) {
        for (int hh = 0; hh < H; ++hh) {
          for (int t = 0; t < S; ++t) {
            const std::size_t qrow = static_cast<std::size_t>(b * S + t) * 3 * D + hh * hd;
            const float* pr = pp + ((static_cast<std::size_t>(b) * H + hh) * S + t) * S;
            const float* dout = datt + static_cast<std::size_t>(b * S + t) * D + hh * hd;
            float dot_pdp = 0.0f;
            for (int s = 0; s < S; ++s) {
              const std::size_t vrow =
                  static_cast<std::size_t>(b * S + s) * 3 * D + 2 * D + hh * hd;
              float d = 0.0f;
              for (int j = 0; j < hd; ++j) {
                d += dout[j] * qkv[vrow + j];
                dqkv[vrow + j] += pr[s] * dout[j];  // dV
              }
              dp[s] = d;
              dot_pdp += pr[s] * d;
            }
            for (int s = 0; s < S; ++s) {
              const float ds = pr[s] * (dp[s] - dot_pdp) * scale;  // d(score) incl. scale
              const std::size_t krow = static_cast<std::size_t>(b * S + s) * 3 * D + D + hh * hd;
              for (int j = 0; j < hd; ++j) {
                dqkv[qrow + j] += ds * qkv[krow + j];
                dqkv[krow + j] += ds * qkv[qrow + j];
              }
            }
          }
        }
      }
    }
    linearBackward(dqkv_, A.h_in, L.in_w, grad(L.in_w), grad(L.in_b), dh_);
    dh_.add_(dr_);  // d(h_in) = residual + attention
  }
  at::mm_out(grad(emb_w_), dh_.t(), x_);
  columnSum(ptr(dh_), N, D, ptr(grad(emb_b_)));
  {
    float* gp = ptr(grad(pos_));
    std::fill_n(gp, S * D, 0.0f);
    const float* dh = ptr(dh_);
    for (int n = 0; n < N; ++n)
      for (int k = 0; k < D; ++k) gp[(n % S) * D + k] += dh[n * D + k];
  }
  return loss;
}

void fusedAdamStep(torch::optim::Adam& opt) {
  torch::NoGradGuard no_grad;
  for (auto& group : opt.param_groups()) {
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    if (o.weight_decay() != 0.0 || o.amsgrad()) {
      opt.step();
      return;
    }
  }
  auto& states = opt.state();
  for (auto& group : opt.param_groups()) {
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    const float b1 = static_cast<float>(std::get<0>(o.betas()));
    const float b2 = static_cast<float>(std::get<1>(o.betas()));
    const float eps = static_cast<float>(o.eps());
    for (Tensor& p : group.params()) {
      const Tensor& g = p.grad();
      if (!g.defined()) continue;
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto it = states.find(key);
      if (it == states.end()) {  // first step: the state torch::optim::Adam would create
        auto st = std::make_unique<torch::optim::AdamParamState>();
        st->step(0);
        st->exp_avg(torch::zeros_like(p));
        st->exp_avg_sq(torch::zeros_like(p));
        it = states.emplace(key, std::move(st)).first;
      }
      auto& st = static_cast<torch::optim::AdamParamState&>(*it->second);
      st.step(st.step() + 1);
      const double bc1 = 1.0 - std::pow(std::get<0>(o.betas()), static_cast<double>(st.step()));
      const double bc2 = 1.0 - std::pow(std::get<1>(o.betas()), static_cast<double>(st.step()));
      const float step_size = static_cast<float>(o.lr() / bc1);
      const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
      float* w = p.data_ptr<float>();
      const float* gr = g.data_ptr<float>();
      float* m = st.exp_avg().data_ptr<float>();
      float* v = st.exp_avg_sq().data_ptr<float>();
      const std::int64_t n = p.numel();
      for (std::int64_t i = 0; i < n; ++i) {
        m[i] = b1 * m[i] + (1.0f - b1) * gr[i];
        v[i] = b2 * v[i] + (1.0f - b2) * gr[i] * gr[i];
        w[i] -= step_size * m[i] / (std::sqrt(v[i]) * inv_sqrt_bc2 + eps);
      }
    }
  }
}

}  // namespace agsp::predictor
