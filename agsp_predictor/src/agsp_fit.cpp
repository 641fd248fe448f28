// AgspModel::fitUniform in a translation unit of its own: update() is called here exactly as
// from the tools that had this loop before (agsp_predictor_study, the refinement), so the
// compiler cannot inline it into the loop and contract its arithmetic differently; their
// committed results reproduce bit for bit.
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
