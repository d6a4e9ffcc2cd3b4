// Onset strength and onset detection exactly as librosa (>= 0.10) computes them with default
// arguments - the audio half of the BEAT2 beat-consistency (BC) metric, which calls
// librosa.onset.onset_detect(y, sr=16000, hop_length=512, units='time').
//
// Envelope: the mel spectrogram (spectrum.h: n_fft 2048, hop 512, 128 Slaney bands to sr/2) in
// dB (ref 1, amin 1e-10, top_db 80); per frame the mean over bands of max(0, S[:,t] - S[:,t-lag]);
// left-padded with lag + n_fft/(2 hop) zeros and cut to the frame count. Because of that padding
// value j of the envelope measures the rise of the frame whose window ENDS at sample j*hop, so a
// sharp onset at sample s is first seen at frame floor(s/hop) + 1 and first reported there or one
// frame later: librosa's onset times are late by 0..2 hops (0..64 ms at 16 kHz, about 25 ms on
// average; the bias of librosa issue #1052). This port keeps it, since the BC metric is defined
// by it.
//
// Detection: the envelope is shifted to min 0 and scaled to max 1, then peak-picked greedily
// (peak_pick). librosa's default windows at sr 16000, hop 512 are pre_max 0, post_max 1,
// pre_avg 3, post_avg 4, wait 0: the local-maximum test covers only x[n] itself, so two
// adjacent frames can both be reported for one sound. Kept too, for the same reason.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sh/audio/spectrum.h"

namespace sh::audio {

struct OnsetOptions {
  MelOptions mel;        // librosa defaults: n_fft 2048, hop 512, 128 mels, 0 .. sr/2
  double amin = 1e-10;   // power_to_db floor
  double top_db = 80.0;  // power_to_db clamp
  int lag = 1;           // frames between the compared spectra (librosa max_size = 1 only)
};

// librosa.onset.onset_strength(y=samples, sr=sample_rate): one value per centred frame
// (1 + N/hop values), the first lag + n_fft/(2 hop) of them 0.
std::vector<float> onset_strength(const std::vector<float>& samples, int sample_rate,
                                  const OnsetOptions& options = {});
// The same from a dB mel spectrogram (n_mels x frames), for callers that already have one.
std::vector<float> onset_strength_from_db(const Eigen::MatrixXf& mel_db, int lag = 1, int n_fft = 2048,
                                          int hop = 512);

// librosa.util.peak_pick. Frame n is a peak if
//   x[n] == max x[n - pre_max : n + post_max]   and   x[n] >= mean x[n - pre_avg : n + post_avg] + delta
// (Python half-open slices, clipped to the array); scanning left to right, after a peak the next
// `wait` frames are skipped.
struct PeakPickOptions {
  int pre_max = 0;
  int post_max = 1;
  int pre_avg = 3;
  int post_avg = 4;
  int wait = 0;
  double delta = 0.07;
};
// librosa.onset.onset_detect's windows: pre_max = 0.03 sr // hop, post_max = 0.00 sr // hop + 1,
// pre_avg = 0.10 sr // hop, post_avg = 0.10 sr // hop + 1, wait = 0.03 sr // hop, delta 0.07,
// with Python's float floor division (16000 / 512 -> 0, 1, 3, 4, 0).
PeakPickOptions librosa_peak_pick_options(int sample_rate, int hop = 512);
std::vector<int> peak_pick(const std::vector<float>& x, const PeakPickOptions& options);

struct OnsetDetectOptions {
  OnsetOptions strength;
  std::optional<PeakPickOptions> pick;  // unset: librosa_peak_pick_options(sr, hop)
  bool normalize = true;                // librosa normalize=True: x -> (x - min) / max
};

struct Onsets {
  int sample_rate = 0;
  int hop = 0;
  std::vector<float> envelope;  // onset_strength, NOT normalised
  std::vector<int> frames;      // detected frames, increasing
  std::vector<double> times;    // frames * hop / sample_rate, seconds (librosa units='time')
};

// librosa.onset.onset_detect(y, sr, hop_length). An envelope that is zero everywhere (silence)
// gives no onsets.
Onsets detect_onsets(const std::vector<float>& samples, int sample_rate,
                     const OnsetDetectOptions& options = {});
// The detection step alone, on an envelope from onset_strength.
std::vector<int> pick_onsets(const std::vector<float>& envelope, const PeakPickOptions& pick,
                             bool normalize = true);

}  // namespace sh::audio
