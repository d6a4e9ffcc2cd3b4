// Per-motion-frame features: the exact frame grid, the columns, and alignment over 10 minutes.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "audio_test_util.h"
#include "sh/audio/features.h"

namespace sa = sh::audio;
namespace st = sh::audio::testing;

TEST(AudioFrameGrid, SpansTileTheSamplesExactly) {
  for (int sr : {8000, 16000, 22050, 44100, 48000}) {
    for (int fps : {25, 30, 50, 60}) {
      const double step = double(sr) / fps;
      int64_t prev_end = 0;
      auto check = [&](int64_t k) {
        const sa::SampleSpan s = sa::motion_frame_span(k, sr, fps);
        // round half up of k * sr / fps, checked in long double (exact for these sizes).
        const long double exact = static_cast<long double>(k) * sr / fps;
        EXPECT_EQ(s.begin, std::llround(exact)) << sr << "/" << fps << " frame " << k;
        EXPECT_EQ(s.end, sa::motion_frame_span(k + 1, sr, fps).begin);
        EXPECT_GE(s.size(), static_cast<int64_t>(std::floor(step)));
        EXPECT_LE(s.size(), static_cast<int64_t>(std::ceil(step)));
      };
      for (int64_t k = 0; k < 5000; ++k) {
        check(k);
        EXPECT_EQ(sa::motion_frame_span(k, sr, fps).begin, prev_end);  // no gap, no overlap
        prev_end = sa::motion_frame_span(k, sr, fps).end;
      }
      for (int64_t k = 10 * 3600 * int64_t(fps) - 100; k < 10 * 3600 * int64_t(fps); ++k) check(k);  // 10 h in
    }
  }
  EXPECT_EQ(sa::motion_frame_span(0, 16000).begin, 0);
  EXPECT_EQ(sa::motion_frame_span(1, 16000).begin, 533);   // 533.33
  EXPECT_EQ(sa::motion_frame_span(2, 16000).begin, 1067);  // 1066.67
  EXPECT_EQ(sa::motion_frame_span(3, 16000).begin, 1600);
  // After 10 minutes the grid is exactly on time; a fixed 533-sample step would be 6000 samples
  // (375 ms) early.
  EXPECT_EQ(sa::motion_frame_span(18000, 16000).begin, 9600000);
  EXPECT_EQ(18000 * 533, 9600000 - 6000);
  EXPECT_THROW(sa::motion_frame_span(-1, 16000), std::invalid_argument);
  EXPECT_THROW(sa::motion_frame_span(0, 16000, 0), std::invalid_argument);
}

TEST(AudioFrameGrid, FrameCountAndSampleLookup) {
  EXPECT_EQ(sa::motion_frame_count(9600000, 16000), 18000);
  EXPECT_EQ(sa::motion_frame_count(1025600, 16000), 1923);  // 64.1 s
  EXPECT_EQ(sa::motion_frame_count(533, 16000), 0);         // 533 samples < 1/30 s
  EXPECT_EQ(sa::motion_frame_count(534, 16000), 1);
  EXPECT_EQ(sa::motion_frame_count(0, 16000), 0);
  for (int64_t n : {int64_t(0), int64_t(533), int64_t(534), int64_t(16000), int64_t(1025600), int64_t(57600001)}) {
    const int64_t f = sa::motion_frame_count(n, 16000);
    // f whole frames of exactly 1/30 s fit in n samples, f + 1 do not; and the rounded grid's
    // last frame never runs past the audio.
    EXPECT_LE(f * 16000, n * 30);
    EXPECT_GT((f + 1) * 16000, n * 30);
    if (f > 0) {
      EXPECT_LE(sa::motion_frame_span(f - 1, 16000).end, n);
    }
  }
  for (int64_t s = 0; s < 40000; ++s) {
    const int64_t k = sa::motion_frame_at_sample(s, 16000);
    const sa::SampleSpan span = sa::motion_frame_span(k, 16000);
    ASSERT_TRUE(span.begin <= s && s < span.end) << s;
  }
  for (int64_t s = 576000000; s < 576002000; ++s) {  // 10 h
    const sa::SampleSpan span = sa::motion_frame_span(sa::motion_frame_at_sample(s, 16000), 16000);
    ASSERT_TRUE(span.begin <= s && s < span.end) << s;
  }
}

TEST(AudioAmplitude, ForwardRunningMaximum) {
  std::vector<float> y = st::noise_floor(5000, 0.3, 9);
  for (int window : {1, 7, 1024}) {
    const std::vector<float> a = sa::amplitude_envelope(y, window);
    ASSERT_EQ(a.size(), y.size());
    const size_t last_full = y.size() - window;
    for (size_t i = 0; i < y.size(); ++i) {
      const size_t from = std::min(i, last_full);
      float m = 0.0f;
      for (size_t j = from; j < from + window; ++j) m = std::max(m, std::fabs(y[j]));
      ASSERT_EQ(a[i], m) << "window " << window << " sample " << i;
    }
  }
  const std::vector<float> short_clip{0.1f, -0.5f, 0.2f};
  EXPECT_EQ(sa::amplitude_envelope(short_clip, 1024), (std::vector<float>{0.5f, 0.5f, 0.5f}));
  EXPECT_TRUE(sa::amplitude_envelope({}, 1024).empty());
}

TEST(AudioFrameFeatures, ColumnsMatchTheirDefinition) {
  const st::Stimulus s = st::make_stimulus(st::Event::kBurst, 7.3, 0.45, 0.05, 0.8, 1e-3, 21);
  const sa::FrameFeatures f = sa::frame_features(s.samples, 16000);
  const int64_t n = static_cast<int64_t>(s.samples.size());
  ASSERT_EQ(f.num_frames(), n * 30 / 16000);
  EXPECT_EQ(f.fps, 30);
  EXPECT_EQ(f.sample_rate, 16000);
  const std::vector<float> env = sa::onset_strength(s.samples, 16000);
  for (int64_t k = 0; k < f.num_frames(); ++k) {
    const sa::SampleSpan span = sa::motion_frame_span(k, 16000);
    float peak = 0.0f, onset = 0.0f;
    int envelope_frames = 0;
    for (int64_t i = span.begin; i < span.end; ++i) peak = std::max(peak, std::fabs(s.samples[i]));
    for (size_t j = 0; j < env.size(); ++j) {
      const int64_t at = static_cast<int64_t>(j) * 512;
      if (at >= span.begin && at < span.end) {
        onset = std::max(onset, env[j]);
        ++envelope_frames;
      }
    }
    EXPECT_TRUE(envelope_frames == 1 || envelope_frames == 2) << k;  // 533/534-sample spans, hop 512
    ASSERT_EQ(f.values(k, sa::kAmplitude), peak) << k;
    ASSERT_EQ(f.values(k, sa::kOnset), onset) << k;
  }
}

TEST(AudioFrameFeatures, CallerChosenFrameCount) {
  const std::vector<float> y = st::noise_floor(16000 * 2 + 100, 0.1, 4);  // 60 whole frames
  const sa::FrameFeatures all = sa::frame_features(y, 16000);
  ASSERT_EQ(all.num_frames(), 60);
  sa::FrameFeatureOptions o;
  o.num_frames = 40;
  const sa::FrameFeatures fewer = sa::frame_features(y, 16000, o);
  ASSERT_EQ(fewer.num_frames(), 40);
  EXPECT_TRUE(fewer.values == all.values.topRows(40));
  o.num_frames = 64;  // the motion is 4 frames longer than the audio
  const sa::FrameFeatures more = sa::frame_features(y, 16000, o);
  ASSERT_EQ(more.num_frames(), 64);
  EXPECT_TRUE(more.values.topRows(60) == all.values);
  EXPECT_GT(more.values(60, sa::kAmplitude), 0.0f);  // frame 60 holds the last 100 samples
  for (int k = 61; k < 64; ++k) {
    EXPECT_EQ(more.values(k, sa::kAmplitude), 0.0f);
    EXPECT_EQ(more.values(k, sa::kOnset), 0.0f);
  }
  o.num_frames = 0;
  EXPECT_EQ(sa::frame_features(y, 16000, o).num_frames(), 0);
}

// 10 minutes of clicks at known samples. The frame grid must not drift: the feature count equals
// the motion frame count, the amplitude column rises in exactly the frame holding each click, and
// the first and the last click - placed at the same phase against both the hop grid and the
// motion grid (12 800 samples = 25 hops = 24 frames) - show the same onset latency. The last one
// sits 384 samples before a hop boundary, where librosa reports it at that boundary (24 ms late),
// so its detected onset lands within one motion frame of its true time.
TEST(AudioFrameFeatures, TenMinutesStayAligned) {
  const int64_t n = 600 * 16000;
  std::vector<float> y = st::noise_floor(n, 1e-3, 77);
  const int64_t period = 12800;
  const int64_t first = period + 128, last = first + 745 * period;
  ASSERT_LT(last + 16000, n);
  std::vector<int64_t> clicks{first};
  std::vector<double> amps{0.5};
  std::mt19937 rng(78);
  std::uniform_real_distribution<double> gap(0.5, 1.0), amp(0.05, 0.8);
  for (int64_t s = first + int64_t(gap(rng) * 16000); s < last - 8000; s += int64_t(gap(rng) * 16000)) {
    clicks.push_back(s);
    amps.push_back(amp(rng));
  }
  clicks.push_back(last);
  amps.push_back(0.5);
  for (size_t i = 0; i < clicks.size(); ++i) {
    // The first and the last click get the same waveform (the same noise draw).
    std::mt19937 shape(i == 0 || i + 1 == clicks.size() ? 5u : uint32_t(1000 + i));
    st::add_event(&y, st::Event::kClick, clicks[i], amps[i], 0.0, &shape);
  }

  const sa::FrameFeatures f = sa::frame_features(y, 16000);
  ASSERT_EQ(f.num_frames(), 18000);
  ASSERT_EQ(f.num_frames(), sa::motion_frame_count(n, 16000));
  EXPECT_EQ(sa::motion_frame_span(f.num_frames() - 1, 16000).end, n);  // the frames cover every sample

  for (size_t i = 0; i < clicks.size(); ++i) {
    const int64_t k = sa::motion_frame_at_sample(clicks[i], 16000);
    // Frame k - 1 holds only the noise floor (peak ~4e-3); frame k holds the click's start.
    EXPECT_LT(f.values(k - 1, sa::kAmplitude), 0.01f) << "click " << i;
    EXPECT_GT(f.values(k, sa::kAmplitude), 5.0f * f.values(k - 1, sa::kAmplitude)) << "click " << i;
  }

  auto onset_peak_frame = [&](int64_t s) {
    const int64_t k = sa::motion_frame_at_sample(s, 16000);
    int64_t best = k - 3;
    for (int64_t j = k - 3; j <= k + 4; ++j) {
      if (f.values(j, sa::kOnset) > f.values(best, sa::kOnset)) best = j;
    }
    return best - k;
  };
  const int64_t lag_first = onset_peak_frame(first), lag_last = onset_peak_frame(last);
  EXPECT_EQ(lag_first, lag_last);
  EXPECT_GE(lag_last, 0);
  EXPECT_LE(lag_last, 2);

  const sa::Onsets o = sa::detect_onsets(y, 16000);
  const st::MatchReport r = st::match_onsets(clicks, o.frames);
  EXPECT_EQ(r.found, r.events) << r.missed;
  EXPECT_EQ(r.unattributed, 0) << r.false_ones;
  auto first_detection = [&](int64_t s) {
    for (double t : o.times) {
      if (t > double(s) / 16000) return t;
    }
    return -1.0;
  };
  const double t_last = double(last) / 16000, d_last = first_detection(last) - t_last;
  const double d_first = first_detection(first) - double(first) / 16000;
  std::cout << clicks.size() << " clicks over 10 min; last click at " << t_last << " s detected " << 1e3 * d_last
            << " ms late (first click " << 1e3 * d_first << " ms); onset-feature lag " << lag_last << " frames\n";
  ::testing::Test::RecordProperty("last_onset_latency_ms", std::to_string(1e3 * d_last));
  EXPECT_GT(d_last, 0.0);
  EXPECT_LE(d_last, 1.0 / 30);
  EXPECT_NEAR(d_last, d_first, 1e-9);
  // Its motion frame: within one frame of the frame that holds the click.
  const int64_t k_true = sa::motion_frame_at_sample(last, 16000);
  const int64_t k_det = sa::motion_frame_at_sample(std::llround((t_last + d_last) * 16000), 16000);
  EXPECT_LE(k_det - k_true, 1);
  EXPECT_GE(k_det - k_true, 0);
}

// The 16 kHz channels on the motion frame grid: each frame's first 512 samples of the amplitude
// envelope, and one indicator sample per detected onset, in the frame and at the offset of the
// onset's sample.
TEST(AudioSampleFeatures, ChannelsMatchTheirDefinition) {
  const st::Stimulus s = st::make_stimulus(st::Event::kBurst, 7.3, 0.45, 0.05, 0.8, 1e-3, 21);
  const sa::SampleFeatures f = sa::sample_features(s.samples, 16000);
  const int64_t n = static_cast<int64_t>(s.samples.size());
  constexpr int S = sa::kSamplesPerFrame;
  ASSERT_EQ(f.num_frames(), n * 30 / 16000);
  ASSERT_EQ(f.values.cols(), 2 * S);
  const std::vector<float> env = sa::amplitude_envelope(s.samples, 1024);
  for (int64_t k = 0; k < f.num_frames(); ++k) {
    const int64_t b = sa::motion_frame_span(k, 16000).begin;
    for (int i = 0; i < S; ++i) ASSERT_EQ(f.values(k, i), env[static_cast<size_t>(b + i)]) << k << " " << i;
  }
  const sa::Onsets onsets = sa::detect_onsets(s.samples, 16000);
  ASSERT_GT(onsets.frames.size(), 5u);
  int inside = 0;
  for (int j : onsets.frames) {
    const int64_t at = int64_t(j) * onsets.hop;
    const int64_t k = sa::motion_frame_at_sample(at, 16000);
    if (k >= f.num_frames()) continue;
    ++inside;
    const int64_t i = std::min<int64_t>(at - sa::motion_frame_span(k, 16000).begin, S - 1);
    EXPECT_EQ(f.values(k, S + i), 1.0f) << "onset at sample " << at;
  }
  EXPECT_EQ(f.values.rightCols(S).sum(), static_cast<float>(inside));  // nothing else is marked
  // A longer motion than the audio: the frames past it are zero in both channels.
  const sa::SampleFeatures more = sa::sample_features(s.samples, 16000, f.num_frames() + 3);
  EXPECT_TRUE(more.values.topRows(f.num_frames() - 1) == f.values.topRows(f.num_frames() - 1));
  EXPECT_EQ(more.values.bottomRows(2).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(sa::sample_features({}, 16000, 4).values.cwiseAbs().maxCoeff(), 0.0f);
}
