// Centred STFT frames, the Slaney mel filterbank and the mel power spectrogram.
#include "sh/audio/spectrum.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "checks.h"
#include "fft.h"

namespace sh::audio {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Slaney's scale: linear part 200/3 Hz per mel up to 1 kHz (= 15 mel), then log steps of
// ln(6.4)/27 per mel.
constexpr double kLinearHzPerMel = 200.0 / 3.0;
constexpr double kBreakHz = 1000.0;
constexpr double kBreakMel = kBreakHz / kLinearHzPerMel;  // 15
const double kLogStep = std::log(6.4) / 27.0;

// Fills fft.input() with the windowed frame centred on sample `centre`, zeros outside the clip.
void load_frame(const std::vector<float>& y, int64_t centre, const std::vector<double>& window,
                detail::RealFft& fft) {
  const int n = fft.size();
  const int64_t start = centre - n / 2;
  const int64_t size = static_cast<int64_t>(y.size());
  double* in = fft.input();
  if (start >= 0 && start + n <= size) {
    const float* src = y.data() + start;
    for (int m = 0; m < n; ++m) in[m] = window[m] * src[m];
    return;
  }
  for (int m = 0; m < n; ++m) {
    const int64_t i = start + m;
    in[m] = (i >= 0 && i < size) ? window[m] * y[static_cast<size_t>(i)] : 0.0;
  }
}

void check_stft(const std::vector<float>& samples, int n_fft, int hop, const char* fn) {
  detail::require_positive(n_fft, fn, "n_fft");
  detail::require_positive(hop, fn, "hop");
  detail::require_finite(samples, fn);
}

}  // namespace

std::vector<double> hann_window(int n) {
  detail::require_positive(n, "hann_window", "n");
  std::vector<double> w(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) w[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * i / n);
  return w;
}

int64_t stft_frame_count(int64_t num_samples, int hop) {
  detail::require_positive(hop, "stft_frame_count", "hop");
  return 1 + num_samples / hop;
}

Eigen::MatrixXd power_spectrogram(const std::vector<float>& samples, int n_fft, int hop) {
  check_stft(samples, n_fft, hop, "power_spectrogram");
  const int64_t frames = stft_frame_count(static_cast<int64_t>(samples.size()), hop);
  const std::vector<double> window = hann_window(n_fft);
  detail::RealFft fft(n_fft);
  Eigen::MatrixXd P(fft.bins(), frames);
  for (int64_t t = 0; t < frames; ++t) {
    load_frame(samples, t * hop, window, fft);
    fft.execute();
    for (int k = 0; k < fft.bins(); ++k) P(k, t) = std::norm(fft.output()[k]);
  }
  return P;
}

double hz_to_mel(double hz) {
  if (hz < kBreakHz) return hz / kLinearHzPerMel;
  return kBreakMel + std::log(hz / kBreakHz) / kLogStep;
}

double mel_to_hz(double mel) {
  if (mel < kBreakMel) return mel * kLinearHzPerMel;
  return kBreakHz * std::exp(kLogStep * (mel - kBreakMel));
}

std::vector<double> mel_frequencies(int n, double fmin, double fmax) {
  detail::require_positive(n, "mel_frequencies", "n");
  const double lo = hz_to_mel(fmin), hi = hz_to_mel(fmax);
  std::vector<double> hz(static_cast<size_t>(n));
  if (n == 1) {
    hz[0] = mel_to_hz(lo);
    return hz;
  }
  // numpy.linspace: start + i * step, the last point exactly the stop.
  const double step = (hi - lo) / (n - 1);
  for (int i = 0; i < n; ++i) hz[i] = mel_to_hz(i == n - 1 ? hi : lo + i * step);
  return hz;
}

MelFilterbank mel_filterbank(int sample_rate, int n_fft, int n_mels, double fmin, double fmax) {
  const char* fn = "mel_filterbank";
  detail::require_positive(sample_rate, fn, "sample_rate");
  detail::require_positive(n_fft, fn, "n_fft");
  detail::require_positive(n_mels, fn, "n_mels");
  if (fmax <= 0.0) fmax = sample_rate / 2.0;
  detail::require(fmin >= 0.0 && fmin < fmax, fn,
                  "need 0 <= fmin < fmax, got fmin " + std::to_string(fmin) + ", fmax " + std::to_string(fmax));

  const int bins = n_fft / 2 + 1;
  const std::vector<double> edge = mel_frequencies(n_mels + 2, fmin, fmax);
  MelFilterbank fb;
  fb.sample_rate = sample_rate;
  fb.n_fft = n_fft;
  fb.weights = Eigen::MatrixXd::Zero(n_mels, bins);
  fb.first.assign(static_cast<size_t>(n_mels), 0);
  fb.last.assign(static_cast<size_t>(n_mels), 0);
  const double bin_hz = static_cast<double>(sample_rate) / n_fft;
  for (int i = 0; i < n_mels; ++i) {
    const double lo = edge[i], mid = edge[i + 1], hi = edge[i + 2];
    const double area_norm = 2.0 / (hi - lo);
    int first = bins, last = 0;
    for (int k = 0; k < bins; ++k) {
      const double f = k * bin_hz;
      const double rising = (f - lo) / (mid - lo);
      const double falling = (hi - f) / (hi - mid);
      const double w = std::max(0.0, std::min(rising, falling));
      if (w > 0.0) {
        fb.weights(i, k) = w * area_norm;
        first = std::min(first, k);
        last = k + 1;
      }
    }
    fb.first[i] = first < last ? first : 0;
    fb.last[i] = first < last ? last : 0;
  }
  return fb;
}

Eigen::MatrixXf mel_spectrogram(const std::vector<float>& samples, int sample_rate, const MelOptions& o) {
  check_stft(samples, o.n_fft, o.hop, "mel_spectrogram");
  const MelFilterbank fb = mel_filterbank(sample_rate, o.n_fft, o.n_mels, o.fmin, o.fmax);
  const int64_t frames = stft_frame_count(static_cast<int64_t>(samples.size()), o.hop);
  const std::vector<double> window = hann_window(o.n_fft);
  detail::RealFft fft(o.n_fft);
  std::vector<double> power(static_cast<size_t>(fft.bins()));
  Eigen::MatrixXf M(o.n_mels, frames);
  // Frame by frame: only the mel bands are kept, never the (n_fft/2+1) x frames spectrogram.
  for (int64_t t = 0; t < frames; ++t) {
    load_frame(samples, t * o.hop, window, fft);
    fft.execute();
    const std::complex<double>* X = fft.output();
    for (int k = 0; k < fft.bins(); ++k) power[k] = std::norm(X[k]);
    for (int i = 0; i < o.n_mels; ++i) {
      double acc = 0.0;
      for (int k = fb.first[i]; k < fb.last[i]; ++k) acc += fb.weights(i, k) * power[k];
      M(i, t) = static_cast<float>(acc);
    }
  }
  return M;
}

void power_to_db(Eigen::MatrixXf* S, double amin, double top_db) {
  detail::require(S != nullptr, "power_to_db", "null matrix");
  detail::require(amin > 0.0, "power_to_db", "amin must be positive, got " + std::to_string(amin));
  float peak = -std::numeric_limits<float>::infinity();
  for (Eigen::Index j = 0; j < S->cols(); ++j) {
    for (Eigen::Index i = 0; i < S->rows(); ++i) {
      float& v = (*S)(i, j);
      v = static_cast<float>(10.0 * std::log10(std::max(amin, static_cast<double>(v))));
      peak = std::max(peak, v);
    }
  }
  if (top_db < 0.0 || S->size() == 0) return;
  const float floor_db = static_cast<float>(peak - top_db);
  // A plain loop: Eigen's AVX-512 cwiseMax trips a false -Wmaybe-uninitialized in GCC 12.
  float* v = S->data();
  for (Eigen::Index i = 0; i < S->size(); ++i) v[i] = std::max(v[i], floor_db);
}

}  // namespace sh::audio
