#include "agsp_leg_controller/colored_noise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace agsp::leg_controller {
namespace {

int powerOfTwoAtLeast(int n) {
  int p = 1;
  while (p < n) p *= 2;
  return p;
}

// In-place iterative radix-2 transform x_t = sum_k c_k exp(+2 pi i k t / n) (no 1/n: the
// amplitudes carry the scale).
void inverseFft(std::vector<double>& re, std::vector<double>& im) {
  const std::size_t n = re.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) {
      std::swap(re[i], re[j]);
      std::swap(im[i], im[j]);
    }
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = 2.0 * M_PI / static_cast<double>(len);
    const double wr = std::cos(ang), wi = std::sin(ang);
    for (std::size_t i = 0; i < n; i += len) {
      double cr = 1.0, ci = 0.0;
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::size_t a = i + k, b = i + k + len / 2;
        const double tr = re[b] * cr - im[b] * ci, ti = re[b] * ci + im[b] * cr;
        re[b] = re[a] - tr;
        im[b] = im[a] - ti;
        re[a] += tr;
        im[a] += ti;
        const double nr = cr * wr - ci * wi;
        ci = cr * wi + ci * wr;
        cr = nr;
      }
    }
  }
}

}  // namespace

ColoredNoise::ColoredNoise(double beta, int channels, int length) : beta_(beta), channels_(channels) {
  if (!(beta >= 0.0 && beta <= 4.0))
    throw std::invalid_argument("ColoredNoise: beta must be in [0, 4], got " + std::to_string(beta));
  if (channels < 1) throw std::invalid_argument("ColoredNoise: channels must be >= 1");
  if (length < 2 || length > (1 << 20))
    throw std::invalid_argument("ColoredNoise: length must be in [2, 2^20], got " + std::to_string(length));
  length_ = powerOfTwoAtLeast(length);
  const int n = length_, half = n / 2;
  // Power law S(f) = f^-beta on f = k/n, the lowest frequency 1/n standing in for f = 0 (a
  // sequence cannot hold a slower component). Real signal: the k = 0 and k = n/2 terms are real
  // and get twice the variance of the others' real and imaginary parts, so beta = 0 is exactly
  // white. Unit variance: var x_t = (2 s_0^2 + 2 s_{n/2}^2 + 4 sum_{0<k<n/2} s_k^2) / n^2.
  amplitude_.resize(half + 1);
  double var = 0.0;
  for (int k = 0; k <= half; ++k) {
    const double f = static_cast<double>(std::max(k, 1)) / n;
    amplitude_[k] = std::pow(f, -beta / 2.0);
    var += (k == 0 || k == half ? 2.0 : 4.0) * amplitude_[k] * amplitude_[k];
  }
  const double scale = 1.0 / std::sqrt(var);  // includes the 1/n of the inverse transform
  for (double& a : amplitude_) a *= scale;
  seq_.resize(static_cast<std::size_t>(channels_) * n);
  re_.resize(n);
  im_.resize(n);
  reset(0);
}

void ColoredNoise::reset(std::uint64_t seed) {
  rng_.seed(seed);
  draw();
}

void ColoredNoise::draw() {
  const int n = length_, half = n / 2;
  std::normal_distribution<double> g(0.0, 1.0);
  for (int c = 0; c < channels_; ++c) {
    re_[0] = std::sqrt(2.0) * amplitude_[0] * g(rng_);
    im_[0] = 0.0;
    for (int k = 1; k < half; ++k) {
      re_[k] = amplitude_[k] * g(rng_);
      im_[k] = amplitude_[k] * g(rng_);
      re_[n - k] = re_[k];  // Hermitian: the signal is real
      im_[n - k] = -im_[k];
    }
    re_[half] = std::sqrt(2.0) * amplitude_[half] * g(rng_);
    im_[half] = 0.0;
    inverseFft(re_, im_);
    for (int t = 0; t < n; ++t) seq_[static_cast<std::size_t>(c) * n + t] = static_cast<float>(re_[t]);
  }
  pos_ = 0;
}

void ColoredNoise::next(float* out) {
  if (pos_ == length_) draw();
  for (int c = 0; c < channels_; ++c) out[c] = seq_[static_cast<std::size_t>(c) * length_ + pos_];
  ++pos_;
}

void ColoredNoise::skip(long steps) {
  while (steps > 0) {
    if (pos_ == length_) draw();
    const long take = std::min<long>(steps, length_ - pos_);
    pos_ += static_cast<int>(take);
    steps -= take;
  }
}

}  // namespace agsp::leg_controller
