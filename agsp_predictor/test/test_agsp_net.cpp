#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "agsp_net.h"
#include "agsp_predictor/agsp_model.h"
#include "agsp_predictor/sequence.h"

using agsp::predictor::AgspConfig;
using agsp::predictor::AgspNet;
using agsp::predictor::EncoderBackprop;

namespace {

AgspConfig config(int layers) {
  AgspConfig c;
  c.token_dim = 7;
  c.seq_len = 5;
  c.d_model = 32;
  c.layers = layers;
  c.heads = 8;
  return c;
}

// Gradients of every parameter from the hand-written pass vs. LibTorch autograd, on the same
// weights and batch. Inputs are scaled so that attention is far from uniform, some ReLUs are
// off and the tanh head is not linear: each part of the backward pass is exercised.
void expectSameGradients(int layers, int rows) {
  AgspConfig c = config(layers);
  torch::manual_seed(3);
  AgspNet net(c);
  torch::Tensor x = torch::randn({rows, c.seq_len, c.token_dim}) * 2.0;
  torch::Tensor t = torch::randn({rows, 3}) * 1.5;

  torch::Tensor y = net->forward(x);
  torch::Tensor loss = torch::mse_loss(y, t);
  loss.backward();
  std::map<std::string, torch::Tensor> reference;
  for (auto& p : net->named_parameters(true)) {
    reference[p.key()] = p.value().grad().clone();
    p.value().mutable_grad() = torch::Tensor();  // the pass must define the grads itself
  }

  EncoderBackprop pass(net, c);
  const double l = pass.lossAndGradients(x.contiguous().data_ptr<float>(),
                                         t.contiguous().data_ptr<float>(), rows);
  EXPECT_NEAR(l, loss.item<double>(), 1e-6 * (1.0 + std::fabs(l)));
  int nonzero = 0;
  for (auto& p : net->named_parameters(true)) {
    const torch::Tensor& g = p.value().grad();
    ASSERT_TRUE(g.defined()) << p.key();
    const torch::Tensor& r = reference[p.key()];
    const double scale = r.abs().max().item<double>();
    const double diff = (g - r).abs().max().item<double>();
    EXPECT_LE(diff, 1e-5 + 1e-4 * scale) << p.key() << " max |grad| " << scale;
    nonzero += scale > 1e-8;
  }
  EXPECT_EQ(nonzero, static_cast<int>(reference.size()));  // no parameter left out
}

}  // namespace

TEST(EncoderBackprop, MatchesAutogradOnTwoLayers) { expectSameGradients(2, 6); }

TEST(EncoderBackprop, MatchesAutogradOnTheThesisArchitecture) { expectSameGradients(8, 4); }

TEST(EncoderBackprop, OverwritesGradientsOnEveryCall) {
  const AgspConfig c = config(2);
  torch::manual_seed(5);
  AgspNet net(c);
  EncoderBackprop pass(net, c);
  torch::Tensor x = torch::randn({3, c.seq_len, c.token_dim});
  torch::Tensor t = torch::randn({3, 3});
  pass.lossAndGradients(x.data_ptr<float>(), t.data_ptr<float>(), 3);
  std::map<std::string, torch::Tensor> first;
  for (auto& p : net->named_parameters(true)) first[p.key()] = p.value().grad().clone();
  // A different batch size in between must not leave stale buffers or accumulated grads.
  torch::Tensor x2 = torch::randn({5, c.seq_len, c.token_dim});
  torch::Tensor t2 = torch::randn({5, 3});
  pass.lossAndGradients(x2.data_ptr<float>(), t2.data_ptr<float>(), 5);
  pass.lossAndGradients(x.data_ptr<float>(), t.data_ptr<float>(), 3);
  for (auto& p : net->named_parameters(true))
    EXPECT_TRUE(torch::allclose(p.value().grad(), first[p.key()], 1e-6, 1e-7)) << p.key();
}

TEST(FusedAdamStep, ContinuesTorchAdamExactly) {
  // Two copies of a network; one steps with torch::optim::Adam, the other with the fused step,
  // on the same gradients; they must stay equal, also when the optimizers swap mid-way (the
  // fused step uses and creates torch's state, so checkpoints stay compatible).
  const AgspConfig c = config(2);
  torch::manual_seed(11);
  AgspNet a(c), b(c);
  {
    torch::NoGradGuard ng;
    auto pa = a->parameters(), pb = b->parameters();
    for (std::size_t i = 0; i < pa.size(); ++i) pb[i].copy_(pa[i]);
  }
  torch::optim::Adam oa(a->parameters(), torch::optim::AdamOptions(1e-2));
  torch::optim::Adam ob(b->parameters(), torch::optim::AdamOptions(1e-2));
  for (int step = 0; step < 6; ++step) {
    torch::Tensor x = torch::randn({4, c.seq_len, c.token_dim}), t = torch::randn({4, 3});
    // The same gradients for both: otherwise rounding differences feed back, and entries whose
    // gradient is pure rounding noise (the key bias) get unrelated +-lr Adam steps.
    for (auto& p : a->parameters()) p.mutable_grad() = torch::Tensor();
    torch::mse_loss(a->forward(x), t).backward();
    auto pa = a->parameters(), pb = b->parameters();
    for (std::size_t i = 0; i < pa.size(); ++i) pb[i].mutable_grad() = pa[i].grad().clone();
    oa.step();
    if (step == 3)
      ob.step();  // torch continues the fused step's state
    else
      agsp::predictor::fusedAdamStep(ob);
  }
  auto pa = a->parameters(), pb = b->parameters();
  double max_change = 0.0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(torch::allclose(pa[i], pb[i], 1e-5, 1e-6))
        << i << ": max diff " << (pa[i] - pb[i]).abs().max().item<double>();
  }
  // The networks moved (the comparison is not between two untouched copies).
  torch::manual_seed(11);
  AgspNet fresh(c);
  auto pf = fresh->parameters();
  for (std::size_t i = 0; i < pa.size(); ++i)
    max_change = std::max(max_change, (pa[i] - pf[i]).abs().max().item<double>());
  EXPECT_GT(max_change, 1e-2);
}

namespace {

// Copies an archive (nested sub-archives too); the tensor named `target` (a dotted path, or
// "first-weight" for the first parameter of the first sub-module) gets `value` in element 0.
bool copyArchive(torch::serialize::InputArchive& in, torch::serialize::OutputArchive& out,
                 const std::string& prefix, const std::string& target, float value, bool done) {
  for (const std::string& key : in.keys()) {
    torch::Tensor t;
    torch::serialize::InputArchive sub;
    if (in.try_read(key, t)) {
      const bool hit =
          !done && (prefix + key == target || (target == "first-weight" && !prefix.empty()));
      if (hit) {
        t = t.clone();
        t.view(-1)[0] = value;
        done = true;
      }
      out.write(key, t);
    } else if (in.try_read(key, sub)) {
      torch::serialize::OutputArchive o;
      done = copyArchive(sub, o, prefix + key + ".", target, value, done);
      out.write(key, o);
    }
  }
  return done;
}

}  // namespace

// An exported predictor whose weights or statistics are not finite (written from diverged
// weights, or damaged) would turn every prediction into NaN, and a zero std divides by zero:
// importFrom refuses each by name; an untouched copy of the same file loads.
TEST(AgspModel, ImportRefusesNonFiniteWeightsAndInvalidStatistics) {
  AgspConfig c = config(2);
  const std::string good = testing::TempDir() + "agsp_finite.pt",
                    bad = testing::TempDir() + "agsp_bad.pt";
  agsp::predictor::AgspModel(c).exportTo(good);
  const float nan = std::nanf(""), inf = INFINITY;
  const auto refusal = [&](const std::string& target, float value) {
    torch::serialize::InputArchive in;
    in.load_from(good);
    torch::serialize::OutputArchive out;
    EXPECT_TRUE(copyArchive(in, out, "", target, value, false) || target.empty()) << target;
    out.save_to(bad);
    agsp::predictor::AgspModel m(c);
    try {
      m.importFrom(bad);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal("", 0.0f), "");  // the copy itself is a valid file
  const std::string weight = refusal("first-weight", nan);
  EXPECT_NE(weight.find("non-finite"), std::string::npos) << weight;
  for (const auto& [name, value] : std::map<std::string, float>{{"norm.in_std", 0.0f},
                                                                {"norm.out_std", -1.0f},
                                                                {"norm.in_mean", nan},
                                                                {"norm.out_mean", inf}}) {
    const std::string why = refusal(name, value);
    EXPECT_NE(why.find(name), std::string::npos) << name << ": '" << why << "'";
  }
}

