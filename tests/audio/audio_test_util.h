// Synthetic test signals for lib/audio: a noise floor with clicks, noise bursts or tone bursts
// at known sample positions, and the bookkeeping that matches detected onsets to them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace sh::audio::testing {

constexpr int kRate = 16000;
constexpr int kHop = 512;
constexpr double kPi = 3.14159265358979323846;

enum class Event { kClick, kBurst, kTone };

inline const char* event_name(Event e) {
  switch (e) {
    case Event::kClick: return "click";
    case Event::kBurst: return "burst";
    case Event::kTone: return "tone";
  }
  return "?";
}

// White Gaussian noise of the given RMS (the "room" floor; 1e-3 is -60 dBFS).
inline std::vector<float> noise_floor(int64_t n, double rms, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, rms);
  std::vector<float> y(static_cast<size_t>(n));
  for (auto& v : y) v = static_cast<float>(g(rng));
  return y;
}

// Adds one event starting exactly at sample s (nothing before s).
//  click: 5 ms of noise decaying with a 1 ms time constant (a tap);
//  burst: 30 ms of noise decaying with 8 ms (a plosive-like burst);
//  tone:  150 ms sine at `freq` Hz, 2 ms linear attack, 25 ms exponential decay (a pluck).
inline void add_event(std::vector<float>* y, Event e, int64_t s, double amp, double freq, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double sr = kRate;
  int64_t len = 0;
  switch (e) {
    case Event::kClick: len = static_cast<int64_t>(0.005 * sr); break;
    case Event::kBurst: len = static_cast<int64_t>(0.030 * sr); break;
    case Event::kTone: len = static_cast<int64_t>(0.150 * sr); break;
  }
  for (int64_t i = 0; i < len && s + i < static_cast<int64_t>(y->size()); ++i) {
    const double t = i / sr;
    double v = 0.0;
    switch (e) {
      case Event::kClick: v = g(*rng) * std::exp(-t / 0.001); break;
      case Event::kBurst: v = g(*rng) * std::exp(-t / 0.008); break;
      case Event::kTone:
        v = std::sin(2.0 * kPi * freq * t) * std::min(1.0, t / 0.002) * std::exp(-t / 0.025);
        break;
    }
    (*y)[static_cast<size_t>(s + i)] += static_cast<float>(amp * v);
  }
}

struct Stimulus {
  std::vector<float> samples;
  std::vector<int64_t> onsets;  // true onset samples of the events, increasing (all >= 0.5 s)
};

// Events every `spacing` s (+ uniform jitter of up to one hop, so every phase against the hop
// grid occurs), amplitudes uniform in [amp_lo, amp_hi], tone frequencies uniform in 300..3000 Hz.
inline Stimulus make_stimulus(Event e, double seconds, double spacing, double amp_lo, double amp_hi,
                              double noise_rms, uint32_t seed) {
  Stimulus st;
  const int64_t n = static_cast<int64_t>(seconds * kRate);
  st.samples = noise_floor(n, noise_rms, seed);
  std::mt19937 rng(seed + 1);
  std::uniform_real_distribution<double> jitter(0.0, double(kHop) / kRate), amp(amp_lo, amp_hi),
      freq(300.0, 3000.0);
  for (double t = 0.5; t < seconds - 0.5; t += spacing) {
    const int64_t s = static_cast<int64_t>(std::llround((t + jitter(rng)) * kRate));
    add_event(&st.samples, e, s, amp(rng), freq(rng), &rng);
    st.onsets.push_back(s);
  }
  return st;
}

// librosa's envelope frame j sees the rise of the STFT window that ends at sample j*hop, so the
// first frame that can see an onset at sample s is j0 = floor(s/hop) + 1, at a time in (s, s + hop].
inline int64_t first_frame_seeing(int64_t s) { return s / kHop + 1; }

struct MatchReport {
  int events = 0;
  int found = 0;          // events with a detection at j0 or j0 + 1
  int within_hop = 0;     // events whose first detection is <= one hop (32 ms) after the onset
  int extra = 0;          // further detections attributed to an already-found event
  int start = 0;          // detections at frames <= kStartFrames: the sound itself starting
  int unattributed = 0;   // detections not in [j0, j0 + 2] of any event: false onsets
  double mean_latency_s = 0.0, max_latency_s = 0.0;  // first detection - true onset
  std::string missed;     // "t=..s " for each missed event
  std::string false_ones; // "t=..s " for each false detection
};

// The clip's first samples are an onset too (librosa pads with zeros, so the noise floor starts
// at sample 0); its rise can only show at envelope frames 3 and 4 (frames 0-2 are padding).
constexpr int kStartFrames = 4;

inline MatchReport match_onsets(const std::vector<int64_t>& truth, const std::vector<int>& frames) {
  MatchReport r;
  r.events = static_cast<int>(truth.size());
  std::vector<bool> used(frames.size(), false);
  double latency_sum = 0.0;
  for (int64_t s : truth) {
    const int64_t j0 = first_frame_seeing(s);
    int first = -1;
    for (size_t d = 0; d < frames.size(); ++d) {
      if (frames[d] >= j0 && frames[d] <= j0 + 2) {
        if (first < 0) first = frames[d];
        if (used[d]) continue;
        used[d] = true;
        if (frames[d] != first) ++r.extra;
      }
    }
    if (first >= 0 && first <= j0 + 1) {
      ++r.found;
      const double latency = (double(first) * kHop - double(s)) / kRate;
      latency_sum += latency;
      r.max_latency_s = std::max(r.max_latency_s, latency);
      if (latency <= double(kHop) / kRate) ++r.within_hop;
    } else {
      r.missed += "t=" + std::to_string(double(s) / kRate) + "s ";
    }
  }
  for (size_t d = 0; d < frames.size(); ++d) {
    if (!used[d] && frames[d] <= kStartFrames) {
      used[d] = true;
      ++r.start;
    }
    if (!used[d]) {
      ++r.unattributed;
      r.false_ones += "t=" + std::to_string(double(frames[d]) * kHop / kRate) + "s ";
    }
  }
  if (r.found > 0) r.mean_latency_s = latency_sum / r.found;
  return r;
}

}  // namespace sh::audio::testing
