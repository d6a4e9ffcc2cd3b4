// Per-motion-frame audio features on an exact integer frame grid.
#include "sh/audio/features.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "checks.h"

namespace sh::audio {
namespace {

void check_rates(int sample_rate, int fps, const char* fn) {
  detail::require_positive(sample_rate, fn, "sample_rate");
  detail::require_positive(fps, fn, "fps");
}

// round(k * sr / fps), half up, exactly (k >= 0; int64 holds k * sr for clips of many years).
int64_t frame_start(int64_t k, int sample_rate, int fps) {
  return (2 * k * sample_rate + fps) / (2 * static_cast<int64_t>(fps));
}

}  // namespace

int64_t motion_frame_count(int64_t num_samples, int sample_rate, int fps) {
  check_rates(sample_rate, fps, "motion_frame_count");
  detail::require(num_samples >= 0, "motion_frame_count", "negative sample count");
  return num_samples * fps / sample_rate;
}

SampleSpan motion_frame_span(int64_t frame, int sample_rate, int fps) {
  check_rates(sample_rate, fps, "motion_frame_span");
  detail::require(frame >= 0, "motion_frame_span", "negative frame " + std::to_string(frame));
  return {frame_start(frame, sample_rate, fps), frame_start(frame + 1, sample_rate, fps)};
}

int64_t motion_frame_at_sample(int64_t sample, int sample_rate, int fps) {
  check_rates(sample_rate, fps, "motion_frame_at_sample");
  detail::require(sample >= 0, "motion_frame_at_sample", "negative sample " + std::to_string(sample));
  // The estimate is off by at most one either way because of the half-sample rounding.
  int64_t k = sample * fps / sample_rate;
  while (k > 0 && frame_start(k, sample_rate, fps) > sample) --k;
  while (frame_start(k + 1, sample_rate, fps) <= sample) ++k;
  return k;
}

std::vector<float> amplitude_envelope(const std::vector<float>& samples, int window) {
  detail::require_positive(window, "amplitude_envelope", "window");
  const size_t n = samples.size();
  std::vector<float> a(n, 0.0f);
  if (n == 0) return a;
  if (n < static_cast<size_t>(window)) {
    float peak = 0.0f;
    for (float v : samples) peak = std::max(peak, std::fabs(v));
    std::fill(a.begin(), a.end(), peak);
    return a;
  }
  // Sliding maximum of |y| over [i, i + window) with a monotonic deque of indices: O(n).
  std::deque<size_t> q;
  const size_t w = static_cast<size_t>(window);
  for (size_t j = 0; j < n; ++j) {
    const float v = std::fabs(samples[j]);
    while (!q.empty() && std::fabs(samples[q.back()]) <= v) q.pop_back();
    q.push_back(j);
    if (j + 1 >= w) {
      const size_t i = j + 1 - w;  // window [i, j]
      while (q.front() < i) q.pop_front();
      a[i] = std::fabs(samples[q.front()]);
    }
  }
  std::fill(a.begin() + static_cast<std::ptrdiff_t>(n - w + 1), a.end(), a[n - w]);
  return a;
}

FrameFeatures frame_features(const std::vector<float>& samples, int sample_rate, const FrameFeatureOptions& o) {
  const char* fn = "frame_features";
  check_rates(sample_rate, o.fps, fn);
  detail::require_finite(samples, fn);
  const int64_t n = static_cast<int64_t>(samples.size());
  const int64_t frames = o.num_frames < 0 ? motion_frame_count(n, sample_rate, o.fps) : o.num_frames;

  FrameFeatures out;
  out.sample_rate = sample_rate;
  out.fps = o.fps;
  out.values.setZero(frames, kNumFrameFeatures);
  if (frames == 0) return out;

  const std::vector<float> env = onset_strength(samples, sample_rate, o.onset);
  const int64_t hop = o.onset.mel.hop;
  const int64_t env_frames = static_cast<int64_t>(env.size());
  for (int64_t k = 0; k < frames; ++k) {
    const SampleSpan span = motion_frame_span(k, sample_rate, o.fps);
    if (span.begin >= n) break;  // past the audio: stays zero
    const int64_t end = std::min(span.end, n);
    float peak = 0.0f;
    for (int64_t i = span.begin; i < end; ++i) peak = std::max(peak, std::fabs(samples[i]));
    out.values(k, kAmplitude) = peak;

    // Envelope frames j with j*hop in [begin, end): j in [ceil(begin/hop), ceil(end/hop)).
    const int64_t j0 = (span.begin + hop - 1) / hop;
    const int64_t j1 = std::min((span.end + hop - 1) / hop, env_frames);
    float onset = 0.0f;
    if (j0 < j1) {
      for (int64_t j = j0; j < j1; ++j) onset = std::max(onset, env[j]);
    } else {
      const int64_t mid2 = span.begin + span.end;  // twice the middle sample
      const int64_t j = std::min((mid2 + hop) / (2 * hop), env_frames - 1);
      onset = env[j];
    }
    out.values(k, kOnset) = onset;
  }
  return out;
}

SampleFeatures sample_features(const std::vector<float>& samples, int sample_rate, int64_t num_frames, int fps) {
  const char* fn = "sample_features";
  check_rates(sample_rate, fps, fn);
  detail::require_finite(samples, fn);
  const int64_t n = static_cast<int64_t>(samples.size());
  const int64_t frames = num_frames < 0 ? motion_frame_count(n, sample_rate, fps) : num_frames;
  constexpr int S = kSamplesPerFrame;
  SampleFeatures out;
  out.sample_rate = sample_rate;
  out.fps = fps;
  out.values.setZero(frames, 2 * S);
  if (frames == 0 || n == 0) return out;

  const std::vector<float> env = amplitude_envelope(samples, 1024);
  for (int64_t k = 0; k < frames; ++k) {
    const SampleSpan span = motion_frame_span(k, sample_rate, fps);
    if (span.begin >= n) break;  // past the audio: stays zero
    const int64_t kept = std::min<int64_t>({S, span.size(), n - span.begin});
    for (int64_t i = 0; i < kept; ++i) out.values(k, i) = env[static_cast<size_t>(span.begin + i)];
  }
  const Onsets onsets = detect_onsets(samples, sample_rate);
  for (int f : onsets.frames) {
    const int64_t sample = int64_t(f) * onsets.hop;
    if (sample >= n) continue;
    const int64_t k = motion_frame_at_sample(sample, sample_rate, fps);
    if (k >= frames) continue;
    const int64_t i = std::min<int64_t>(sample - motion_frame_span(k, sample_rate, fps).begin, S - 1);
    out.values(k, S + i) = 1.0f;
  }
  return out;
}

}  // namespace sh::audio
