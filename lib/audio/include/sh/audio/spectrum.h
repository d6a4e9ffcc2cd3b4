// Short-time spectra and the mel filterbank, as librosa (>= 0.10) computes them by default.
//
// Frames are centred: frame t is centred on sample t*hop, the signal being zero-padded by
// n_fft/2 on both sides (librosa >= 0.10, center=True, pad_mode='constant'), so a clip of N
// samples has 1 + N/hop frames. The window is the periodic Hann window (scipy
// get_window('hann', n_fft, fftbins=True)); spectra are unnormalised |FFT|^2. The mel scale is
// Slaney's (linear below 1 kHz, logarithmic above), with Slaney area normalisation
// (librosa.filters.mel(htk=False, norm='slaney')). The FFT is FFTW's.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace sh::audio {

// w[i] = 0.5 - 0.5 cos(2 pi i / n), i = 0..n-1 (periodic: w[0] = 0, w[n/2] = 1).
std::vector<double> hann_window(int n);

// Centred frames librosa gives for num_samples: 1 + num_samples / hop.
int64_t stft_frame_count(int64_t num_samples, int hop);

// |STFT|^2 as a (n_fft/2 + 1) x frames matrix (bins down, frames across, like librosa).
// Meant for short signals and tests: a 10-minute clip is 150 MB here; mel_spectrogram never
// holds the linear spectrogram.
Eigen::MatrixXd power_spectrogram(const std::vector<float>& samples, int n_fft = 2048, int hop = 512);

// Slaney mel scale (librosa htk=False): 3 mel per 200 Hz below 1 kHz (1 kHz = 15 mel), then
// 27 mel per factor 6.4 in frequency.
double hz_to_mel(double hz);
double mel_to_hz(double mel);
// n frequencies equally spaced in mel from fmin to fmax (both included), in Hz.
std::vector<double> mel_frequencies(int n, double fmin, double fmax);

// Triangular filters on the FFT bin frequencies k*sr/n_fft. Band i rises from edge i to edge
// i+1 and falls to edge i+2 of mel_frequencies(n_mels + 2, fmin, fmax), scaled by
// 2 / (edge[i+2] - edge[i]) so each triangle has unit area in Hz.
struct MelFilterbank {
  int sample_rate = 0;
  int n_fft = 0;
  Eigen::MatrixXd weights;  // n_mels x (n_fft/2 + 1)
  // Bins [first[i], last[i]) hold every nonzero weight of band i (empty if first == last).
  std::vector<int> first, last;
  int n_mels() const { return static_cast<int>(weights.rows()); }
};
// fmax <= 0 means sample_rate / 2.
MelFilterbank mel_filterbank(int sample_rate, int n_fft = 2048, int n_mels = 128, double fmin = 0.0,
                             double fmax = 0.0);

struct MelOptions {
  int n_fft = 2048;
  int hop = 512;
  int n_mels = 128;
  double fmin = 0.0;
  double fmax = 0.0;  // <= 0: sample_rate / 2
};

// Mel power spectrogram (power 2), n_mels x frames; librosa.feature.melspectrogram defaults.
// Accumulated in double, stored as float (librosa's dtype for float32 audio).
Eigen::MatrixXf mel_spectrogram(const std::vector<float>& samples, int sample_rate,
                                const MelOptions& options = {});

// In place: S <- 10 log10(max(amin, S)) (ref = 1), then S <- max(S, max(S) - top_db), the max
// taken over the whole matrix (librosa.power_to_db). top_db < 0 disables the clamp.
void power_to_db(Eigen::MatrixXf* S, double amin = 1e-10, double top_db = 80.0);

}  // namespace sh::audio
