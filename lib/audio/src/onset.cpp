// Onset strength (spectral flux of the dB mel spectrogram) and librosa's greedy peak picker.
#include "sh/audio/onset.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "checks.h"

namespace sh::audio {
namespace {

// Python's float floor division a // b (b > 0), including its rounding of the quotient: the
// frame windows must match librosa's `0.03 * sr // hop` exactly, also at rates where the
// quotient is within rounding error of an integer.
int python_floordiv(double a, double b) {
  const double mod = std::fmod(a, b);
  double div = (a - mod) / b;
  if (mod < 0.0) div -= 1.0;  // b > 0: a negative remainder means one step down
  double floordiv = std::floor(div);
  if (div - floordiv > 0.5) floordiv += 1.0;
  return static_cast<int>(floordiv);
}

}  // namespace

std::vector<float> onset_strength_from_db(const Eigen::MatrixXf& S, int lag, int n_fft, int hop) {
  const char* fn = "onset_strength_from_db";
  detail::require_positive(lag, fn, "lag");
  detail::require_positive(n_fft, fn, "n_fft");
  detail::require_positive(hop, fn, "hop");
  const Eigen::Index frames = S.cols(), bands = S.rows();
  std::vector<float> env(static_cast<size_t>(frames), 0.0f);
  if (bands == 0) return env;
  // Rise t compares frame t + lag with frame t. librosa pads lag zeros (the rise belongs to the
  // later frame) plus n_fft / (2 hop) more (its "framing" shift), then cuts to the frame count.
  const Eigen::Index shift = lag + n_fft / (2 * hop);
  for (Eigen::Index t = 0; t + lag < frames; ++t) {
    const Eigen::Index j = t + shift;
    if (j >= frames) break;
    double sum = 0.0;
    for (Eigen::Index i = 0; i < bands; ++i) {
      sum += std::max(0.0, static_cast<double>(S(i, t + lag)) - static_cast<double>(S(i, t)));
    }
    env[static_cast<size_t>(j)] = static_cast<float>(sum / static_cast<double>(bands));
  }
  return env;
}

std::vector<float> onset_strength(const std::vector<float>& samples, int sample_rate, const OnsetOptions& o) {
  detail::require_positive(sample_rate, "onset_strength", "sample_rate");
  Eigen::MatrixXf S = mel_spectrogram(samples, sample_rate, o.mel);
  power_to_db(&S, o.amin, o.top_db);
  return onset_strength_from_db(S, o.lag, o.mel.n_fft, o.mel.hop);
}

PeakPickOptions librosa_peak_pick_options(int sample_rate, int hop) {
  detail::require_positive(sample_rate, "librosa_peak_pick_options", "sample_rate");
  detail::require_positive(hop, "librosa_peak_pick_options", "hop");
  const double sr = sample_rate, h = hop;
  PeakPickOptions p;
  p.pre_max = python_floordiv(0.03 * sr, h);       // 30 ms
  p.post_max = python_floordiv(0.00 * sr, h) + 1;  // 0 ms
  p.pre_avg = python_floordiv(0.10 * sr, h);       // 100 ms
  p.post_avg = python_floordiv(0.10 * sr, h) + 1;  // 100 ms
  p.wait = python_floordiv(0.03 * sr, h);          // 30 ms
  p.delta = 0.07;
  return p;
}

std::vector<int> peak_pick(const std::vector<float>& x, const PeakPickOptions& p) {
  const char* fn = "peak_pick";
  detail::require(p.pre_max >= 0 && p.pre_avg >= 0 && p.wait >= 0, fn,
                  "pre_max, pre_avg and wait must be >= 0");
  detail::require(p.post_max > 0 && p.post_avg > 0, fn, "post_max and post_avg must be > 0");
  const int64_t n = static_cast<int64_t>(x.size());
  // Prefix sums (double) give every clipped window mean in O(1).
  std::vector<double> prefix(static_cast<size_t>(n) + 1, 0.0);
  for (int64_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];

  std::vector<int> peaks;
  int64_t i = 0;
  while (i < n) {
    const int64_t max_lo = std::max<int64_t>(0, i - p.pre_max), max_hi = std::min<int64_t>(n, i + p.post_max);
    float window_max = -std::numeric_limits<float>::infinity();
    for (int64_t k = max_lo; k < max_hi; ++k) window_max = std::max(window_max, x[k]);
    bool peak = x[i] == window_max;
    if (peak) {
      const int64_t lo = std::max<int64_t>(0, i - p.pre_avg), hi = std::min<int64_t>(n, i + p.post_avg);
      const double mean = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
      peak = x[i] >= mean + p.delta;
    }
    if (peak) {
      peaks.push_back(static_cast<int>(i));
      i += p.wait + 1;
    } else {
      ++i;
    }
  }
  return peaks;
}

std::vector<int> pick_onsets(const std::vector<float>& envelope, const PeakPickOptions& pick, bool normalize) {
  // librosa returns nothing for an all-zero envelope (and for a non-finite one).
  bool any = false;
  for (float v : envelope) {
    if (!std::isfinite(v)) return {};
    any = any || v != 0.0f;
  }
  if (!any) return {};
  if (!normalize) return peak_pick(envelope, pick);
  // (x - min) / (max + tiny), in float like librosa's float32 envelope.
  std::vector<float> x = envelope;
  const float lo = *std::min_element(x.begin(), x.end());
  for (float& v : x) v -= lo;
  const float hi = *std::max_element(x.begin(), x.end());
  const float scale = hi + std::numeric_limits<float>::min();
  for (float& v : x) v /= scale;
  return peak_pick(x, pick);
}

Onsets detect_onsets(const std::vector<float>& samples, int sample_rate, const OnsetDetectOptions& o) {
  Onsets out;
  out.sample_rate = sample_rate;
  out.hop = o.strength.mel.hop;
  out.envelope = onset_strength(samples, sample_rate, o.strength);
  const PeakPickOptions pick = o.pick ? *o.pick : librosa_peak_pick_options(sample_rate, out.hop);
  out.frames = pick_onsets(out.envelope, pick, o.normalize);
  out.times.reserve(out.frames.size());
  for (int f : out.frames) out.times.push_back(static_cast<double>(f) * out.hop / sample_rate);
  return out;
}

}  // namespace sh::audio
