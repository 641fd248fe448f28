// AgspModel::fitUniform: the uniform-batch training loop of agsp_predictor_study. It needs no LibTorch, so it lives outside agsp_model.cpp (the one file that
// includes <torch/torch.h>, the slow one to compile).
#include <algorithm>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "agsp_predictor/agsp_model.h"

namespace agsp::predictor {

AgspLosses AgspModel::fitUniform(const float* windows, const float* targets, int rows, int updates,
                                 std::uint64_t seed) {
  if (rows < 1 || updates < 0)
    throw std::invalid_argument("fitUniform needs at least one pair and updates >= 0");
  const int batch = config().batch;
  const std::size_t window = static_cast<std::size_t>(config().seq_len) * config().token_dim;
  std::vector<float> w(static_cast<std::size_t>(batch) * window),
      t(3 * static_cast<std::size_t>(batch));
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, rows - 1);
  AgspLosses last;
  for (int u = 0; u < updates; ++u) {
    for (int b = 0; b < batch; ++b) {
      const std::size_t i = static_cast<std::size_t>(pick(rng));
      std::copy_n(windows + i * window, window, w.data() + static_cast<std::size_t>(b) * window);
      std::copy_n(targets + 3 * i, 3, t.data() + 3 * static_cast<std::size_t>(b));
    }
    last = update(w.data(), t.data(), batch);
  }
  return last;
}

}  // namespace agsp::predictor
