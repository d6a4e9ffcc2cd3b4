// Audio features for the generator: one row per 30 fps motion frame, with no drift.
//
// Motion frame k owns the samples [round(k sr/fps), round((k+1) sr/fps)) (round half up),
// computed per frame from integers, so frames tile the audio exactly and frame 18 000 of a
// 10-minute clip starts on the sample it should - not a fixed 533-sample step, which drifts
// 37 ms per minute at 16 kHz. A clip of N samples has floor(N fps / sr) whole frames.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sh/audio/onset.h"

namespace sh::audio {

struct SampleSpan {
  int64_t begin = 0;
  int64_t end = 0;  // exclusive
  int64_t size() const { return end - begin; }
};

// floor(num_samples * fps / sample_rate).
int64_t motion_frame_count(int64_t num_samples, int sample_rate, int fps = 30);
SampleSpan motion_frame_span(int64_t frame, int sample_rate, int fps = 30);
// The frame whose span holds `sample` (sample >= 0).
int64_t motion_frame_at_sample(int64_t sample, int sample_rate, int fps = 30);

// GestureLSM's per-sample amplitude envelope: a[i] = max |y[i .. i+window-1]| (a forward running
// maximum), the last window-1 values repeating a[N - window]; a clip shorter than the window gets
// max |y| everywhere.
std::vector<float> amplitude_envelope(const std::vector<float>& samples, int window = 1024);

// Columns of FrameFeatures::values, in GestureLSM's channel order [amplitude, onset].
enum FrameFeature : int { kAmplitude = 0, kOnset = 1 };
inline constexpr int kNumFrameFeatures = 2;

struct FrameFeatureOptions {
  int fps = 30;
  int64_t num_frames = -1;  // < 0: motion_frame_count(N); otherwise that many (e.g. the motion's T)
  OnsetOptions onset;       // librosa defaults
};

// values(k, kAmplitude): peak |sample| inside frame k's span (no look-ahead, so a click raises
//   exactly the frame that holds it).
// values(k, kOnset): max of onset_strength (raw, not normalised: comparable across clips) over the
//   envelope frames whose librosa time j*hop falls in the span - the same time convention as the
//   BC metric, so its late bias (onset.h) is in the feature too. At 16 kHz / 30 fps / hop 512 every
//   span holds one or two envelope frames; with settings where a span can hold none, the envelope
//   frame nearest the span's middle is used.
// Frames past the end of the audio (num_frames larger than the clip) are zero in both columns.
struct FrameFeatures {
  int sample_rate = 0;
  int fps = 0;
  Eigen::Matrix<float, Eigen::Dynamic, kNumFrameFeatures, Eigen::RowMajor> values;
  int64_t num_frames() const { return values.rows(); }
};
FrameFeatures frame_features(const std::vector<float>& samples, int sample_rate,
                             const FrameFeatureOptions& options = {});

// The paper's 16 kHz input (GestureLSM's onset + amplitude path), kept on the motion frame grid:
// for motion frame k the first kSamplesPerFrame samples of its span (the span has 533 or 534 at
// 16 kHz / 30 fps; leaving its last ~21 samples out keeps every frame on its exact start sample,
// where GestureLSM's fixed 540-sample stride drifts), in two channels:
//   amplitude  amplitude_envelope(samples, 1024) at those samples
//   onset      1 at the sample of each librosa onset (detect_onsets: frame j at sample j*hop), 0
//              elsewhere; an onset in a span's left-out tail marks the span's last kept sample.
//              (GestureLSM writes the onset frame indices as sample indices, which puts nearly
//              every onset in a file's first 0.1 s; this is the indicator it meant.)
// Row k of values = [amplitude x kSamplesPerFrame | onset x kSamplesPerFrame]; frames past the
// end of the audio are zero. num_frames < 0: motion_frame_count(N).
inline constexpr int kSamplesPerFrame = 512;
struct SampleFeatures {
  int sample_rate = 0;
  int fps = 0;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values;  // frames x 2 kSamplesPerFrame
  int64_t num_frames() const { return values.rows(); }
};
SampleFeatures sample_features(const std::vector<float>& samples, int sample_rate, int64_t num_frames = -1,
                               int fps = 30);

}  // namespace sh::audio
