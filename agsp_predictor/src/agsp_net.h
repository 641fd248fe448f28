#pragma once
// Private to agsp_predictor (includes LibTorch): the AGSP network and its hand-written
// supervised training pass. Not installed; only agsp_model.cpp and the tests include it.

#include <torch/torch.h>

#include <vector>

#include "agsp_predictor/agsp_model.h"

namespace agsp::predictor {

/// \brief The AGSP network: linear token embedding + learned positional embedding ->
/// torch::nn::TransformerEncoder (post-norm, ReLU, no dropout) -> linear head on the last token
/// -> bound * tanh.
struct AgspNetImpl : torch::nn::Module {
  explicit AgspNetImpl(const AgspConfig& c);
  /// x: [B, S, F] normalized -> [B, 3] normalized prediction in [-bound, bound].
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Linear embed;
  torch::nn::TransformerEncoder encoder;
  torch::nn::Linear head;
  torch::Tensor position;  ///< [S, 1, D]
  double bound;
};
TORCH_MODULE(AgspNet);

/// \brief Forward and backward of the supervised loss (mean squared error on normalized
/// targets) of an AgspNet, written out by hand on preallocated buffers.
///
/// Why: the LibTorch autograd pass of the 8-layer encoder at batch 64 is dispatch-bound
/// (~400 small ops forward, more backward; ~10% of its time in sgemm). This pass issues only
/// the matrix products to LibTorch and does attention, LayerNorm, ReLU and the head in plain
/// loops. It writes (overwrites) every parameter's .grad(), so a torch::optim optimizer steps
/// on it exactly as after loss.backward(); the optimizer state and the checkpoint format are
/// unchanged. Equal to autograd to float rounding (tested per parameter).
class EncoderBackprop {
 public:
  EncoderBackprop(AgspNet net, const AgspConfig& c);
  /// \brief x: rows x S x F normalized windows; tn: rows x 3 normalized targets. Returns the
  /// mean squared error; the gradients are in the network's parameters' .grad().
  double lossAndGradients(const float* x, const float* tn, int rows);

 private:
  struct Layer {
    torch::Tensor in_w, in_b, out_w, out_b, l1_w, l1_b, l2_w, l2_b, n1_w, n1_b, n2_w, n2_b;
  };
  struct Acts {  // per layer, kept for the backward pass
    torch::Tensor h_in, qkv, p, att, xhat1, rstd1, h1, f, xhat2, rstd2;
  };
  void resize(int rows);
  static torch::Tensor& grad(torch::Tensor& p);

  AgspNet net_;
  int F_, S_, D_, H_, FF_;
  float bound_;
  torch::Tensor emb_w_, emb_b_, pos_, head_w_, head_b_;
  std::vector<Layer> layers_;
  int rows_ = 0;
  std::vector<Acts> acts_;
  torch::Tensor x_, h_out_, tmp_, dh_, dr_, df_, datt_, dqkv_, y_, z_;
};

/// \brief One Adam step of `opt` in a single fused loop per parameter (torch::optim::Adam's
/// algorithm and state, so checkpoints and a later opt.step() continue it exactly); falls back
/// to opt.step() for weight decay or AMSGrad. Why: opt.step() is ~10 dispatched ops per
/// tensor, ~1300 for the 8-layer encoder, as much time as the products of a small batch.
void fusedAdamStep(torch::optim::Adam& opt);

}  // namespace agsp::predictor
