#pragma once
#include <cstdint>
#include <random>
#include <vector>

namespace agsp::leg_controller {

/// \brief Exploration noise with a power spectrum proportional to 1/f^beta, per channel: beta 0
/// is white (independent steps), 1 pink, 2 red (a random walk's spectrum). Each sample has unit
/// variance in expectation; the caller scales it.
///
/// Why: a walking gait is a motion over tens of steps, and independent per-step noise averages
/// out over them, so it rarely pushes the body far from where the policy keeps it; correlated
/// noise does (Eberhard et al., "Pink Noise Is All You Need", ICLR 2023). Samples come from
/// sequences of `length` steps drawn at once by the spectral method (random Fourier
/// coefficients with the power law's amplitudes, inverse transform); when a sequence is used up
/// the next is drawn, so a stream never ends.
class ColoredNoise {
 public:
  /// \brief beta in [0, 4], channels >= 1, length >= 2 (rounded up to a power of two). Throws
  /// std::invalid_argument naming the bad argument.
  ColoredNoise(double beta, int channels, int length);

  /// \brief Starts a new stream from `seed`: the same seed gives the same samples.
  void reset(std::uint64_t seed);

  /// \brief Writes the next sample of every channel to out[0 .. channels-1].
  void next(float* out);

  /// \brief Skips `steps` samples (a resumed episode continues where its stream was).
  void skip(long steps);

  double beta() const { return beta_; }
  int channels() const { return channels_; }
  /// \brief Samples per drawn sequence (a power of two).
  int length() const { return length_; }

 private:
  void draw();  // fills seq_ (channel-major) with the next sequence of every channel

  double beta_;
  int channels_;
  int length_;
  std::vector<double> amplitude_;  // length_/2 + 1 spectral amplitudes, scaled to unit variance
  std::vector<float> seq_;         // channels_ x length_
  std::vector<double> re_, im_;    // FFT work space
  int pos_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace agsp::leg_controller
