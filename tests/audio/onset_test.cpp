// Onset strength and detection: librosa's definitions on hand-made inputs, then synthetic
// clicks and tone bursts at known times.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "audio_test_util.h"
#include "sh/audio/onset.h"

namespace sa = sh::audio;
namespace st = sh::audio::testing;

TEST(AudioPeakPick, LibrosaDefaultWindows) {
  const sa::PeakPickOptions p = sa::librosa_peak_pick_options(16000, 512);
  EXPECT_EQ(p.pre_max, 0);  // 0.03 * 16000 // 512 = 480 // 512
  EXPECT_EQ(p.post_max, 1);
  EXPECT_EQ(p.pre_avg, 3);  // 1600 // 512
  EXPECT_EQ(p.post_avg, 4);
  EXPECT_EQ(p.wait, 0);
  EXPECT_DOUBLE_EQ(p.delta, 0.07);
  const sa::PeakPickOptions q = sa::librosa_peak_pick_options(22050, 512);  // librosa's default rate
  EXPECT_EQ(q.pre_max, 1);  // 661.5 // 512
  EXPECT_EQ(q.pre_avg, 4);  // 2205 // 512
  EXPECT_EQ(q.post_avg, 5);
  EXPECT_EQ(q.wait, 1);
  const sa::PeakPickOptions r = sa::librosa_peak_pick_options(44100, 256);
  EXPECT_EQ(r.pre_max, 5);   // 1323 // 256
  EXPECT_EQ(r.pre_avg, 17);  // 4410 // 256
  EXPECT_EQ(r.wait, 5);
}

TEST(AudioPeakPick, GreedyWindowsClippedAtTheEdges) {
  const sa::PeakPickOptions d;  // 0, 1, 3, 4, 0, 0.07
  using V = std::vector<float>;
  using I = std::vector<int>;
  EXPECT_EQ(sa::peak_pick(V{0, 0, 1, 0, 0, 0, 0, 0}, d), (I{2}));
  // pre_max = 0, post_max = 1: the max test sees x[n] alone, so a plateau gives two peaks.
  EXPECT_EQ(sa::peak_pick(V{0, 0, 0, 1, 1, 0, 0, 0, 0}, d), (I{3, 4}));
  // Windows clipped at both ends: mean of x[0:4] = 0.25 and of x[1:5] = 0.25.
  EXPECT_EQ(sa::peak_pick(V{1, 0, 0, 0, 0}, d), (I{0}));
  EXPECT_EQ(sa::peak_pick(V{0, 0, 0, 0, 1}, d), (I{4}));
  EXPECT_TRUE(sa::peak_pick(V{}, d).empty());
  // delta: 0.2 >= 0.2/7 + 0.07 but not >= 0.2/7 + 0.18.
  EXPECT_EQ(sa::peak_pick(V{0, 0, 0, 0.2f, 0, 0, 0}, d), (I{3}));
  sa::PeakPickOptions big = d;
  big.delta = 0.18;
  EXPECT_TRUE(sa::peak_pick(V{0, 0, 0, 0.2f, 0, 0, 0}, big).empty());
  // The max window is x[n - pre_max : n + post_max], half-open: post_max = 1 ignores the future.
  sa::PeakPickOptions m = d;
  m.pre_max = 1;
  EXPECT_EQ(sa::peak_pick(V{0, 0, 0, 0.8f, 1, 0, 0, 0, 0}, m), (I{3, 4}));
  m.post_max = 2;
  EXPECT_EQ(sa::peak_pick(V{0, 0, 0, 0.8f, 1, 0, 0, 0, 0}, m), (I{4}));
  // wait: after a peak the next `wait` frames are skipped (greedy, left to right).
  sa::PeakPickOptions w{0, 1, 0, 1, 2, 0.0};
  EXPECT_EQ(sa::peak_pick(V{1, 1, 1, 1, 1, 1, 1}, w), (I{0, 3, 6}));
  w.wait = 0;
  EXPECT_EQ(sa::peak_pick(V{1, 1, 1}, w), (I{0, 1, 2}));
  EXPECT_THROW(sa::peak_pick(V{1}, sa::PeakPickOptions{0, 0, 3, 4, 0, 0.07}), std::invalid_argument);
}

TEST(AudioOnsetStrength, FromDbIsMeanPositiveRiseShiftedThreeFrames) {
  Eigen::MatrixXf S(3, 7);
  S << 0, 10, 10, 5, 5, 30, 0,   //
      0, 0, 20, 20, 25, 25, 0,   //
      0, 4, 1, 10, 10, 10, 50;
  const std::vector<float> e = sa::onset_strength_from_db(S);
  ASSERT_EQ(e.size(), 7u);
  EXPECT_EQ(e[0], 0.0f);
  EXPECT_EQ(e[1], 0.0f);
  EXPECT_EQ(e[2], 0.0f);
  EXPECT_FLOAT_EQ(e[3], (10 + 0 + 4) / 3.0f);  // frame 1 - frame 0
  EXPECT_FLOAT_EQ(e[4], (0 + 20 + 0) / 3.0f);  // frame 2 - frame 1 (the fall 4 -> 1 counts 0)
  EXPECT_FLOAT_EQ(e[5], (0 + 0 + 9) / 3.0f);   // frame 3 - frame 2
  EXPECT_FLOAT_EQ(e[6], (0 + 5 + 0) / 3.0f);   // frame 4 - frame 3; later rises fall off the end
  const std::vector<float> e2 = sa::onset_strength_from_db(S, 2);  // lag 2: shift 2 + 2
  EXPECT_EQ(e2[3], 0.0f);
  EXPECT_FLOAT_EQ(e2[4], (10 + 20 + 1) / 3.0f);  // frame 2 - frame 0
  EXPECT_FLOAT_EQ(e2[5], (0 + 20 + 6) / 3.0f);   // frame 3 - frame 1
  EXPECT_FLOAT_EQ(e2[6], (0 + 5 + 9) / 3.0f);    // frame 4 - frame 2
}

TEST(AudioOnsetStrength, OneValuePerCentredFrame) {
  for (int n : {0, 1, 511, 512, 2048, 16000, 16001}) {
    const std::vector<float> y = st::noise_floor(n, 0.1, 5);
    const std::vector<float> e = sa::onset_strength(y, 16000);
    ASSERT_EQ(e.size(), size_t(1 + n / 512)) << n;
    for (size_t j = 0; j < std::min<size_t>(3, e.size()); ++j) EXPECT_EQ(e[j], 0.0f);
    for (float v : e) EXPECT_GE(v, 0.0f);
  }
}

TEST(AudioOnsetStrength, IndependentOfGain) {
  // dB differences do not see a constant gain, and the 80 dB clamp is relative to the maximum.
  const st::Stimulus s = st::make_stimulus(st::Event::kBurst, 6.0, 0.4, 0.05, 0.5, 1e-3, 11);
  std::vector<float> quiet = s.samples;
  for (auto& v : quiet) v *= 0.05f;
  const sa::Onsets a = sa::detect_onsets(s.samples, 16000), b = sa::detect_onsets(quiet, 16000);
  ASSERT_EQ(a.envelope.size(), b.envelope.size());
  for (size_t j = 0; j < a.envelope.size(); ++j) EXPECT_NEAR(a.envelope[j], b.envelope[j], 2e-3) << j;
  EXPECT_EQ(a.frames, b.frames);
}

TEST(AudioOnsetDetect, SilenceHasNoOnsets) {
  const sa::Onsets o = sa::detect_onsets(std::vector<float>(48000, 0.0f), 16000);
  EXPECT_EQ(o.envelope.size(), size_t(1 + 48000 / 512));
  for (float v : o.envelope) EXPECT_EQ(v, 0.0f);
  EXPECT_TRUE(o.frames.empty());
  EXPECT_TRUE(sa::detect_onsets({}, 16000).frames.empty());
}

TEST(AudioOnsetDetect, RejectsBadInput) {
  std::vector<float> y(4000, 0.0f);
  EXPECT_THROW(sa::detect_onsets(y, 0), std::invalid_argument);
  sa::OnsetDetectOptions o;
  o.strength.mel.hop = 0;
  EXPECT_THROW(sa::detect_onsets(y, 16000, o), std::invalid_argument);
  y[3999] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(sa::detect_onsets(y, 16000), std::invalid_argument);
}

// Every event is found at the first or second envelope frame that can see it, and nothing else
// is reported. The time between a true onset and its first detection - librosa's latency, 0..2
// hops by construction (onset.h) - is measured and printed; the "within 32 ms" is counted.
//
// Strict (no miss, no false detection) for clicks and noise bursts over a -80 or -60 dBFS white
// floor and for pure-sine bursts over -80 dBFS. A pure sine lifts only one or two of the 128 mel
// bands, so over a -60 dBFS floor its rise is close to the floor's own fluctuation: there librosa
// misses or adds about 1 in 2000 (measured over 30 seeds while writing this test), and the test
// allows at most 1 % over its 170 tone events.
TEST(AudioOnsetDetect, SyntheticEventsAtKnownTimes) {
  std::ostringstream table;
  table << "kind   noise  spacing  events found  <=32ms  extra  false  mean/max latency (ms)\n";
  int total = 0, total_within = 0, total_extra = 0, loose_events = 0, loose_errors = 0;
  double worst = 0.0;
  uint32_t seed = 100;
  for (st::Event kind : {st::Event::kClick, st::Event::kBurst, st::Event::kTone}) {
    for (double noise : {1e-4, 1e-3}) {
      for (double spacing : {0.25, 0.4, 0.7, 1.1}) {
        const st::Stimulus s = st::make_stimulus(kind, 20.0, spacing, 0.05, 0.8, noise, ++seed);
        const sa::Onsets o = sa::detect_onsets(s.samples, st::kRate);
        ASSERT_EQ(o.times.size(), o.frames.size());
        for (size_t i = 0; i < o.frames.size(); ++i) {
          ASSERT_DOUBLE_EQ(o.times[i], o.frames[i] * 512.0 / 16000.0);
        }
        const st::MatchReport r = st::match_onsets(s.onsets, o.frames);
        const bool strict = !(kind == st::Event::kTone && noise > 1e-4);
        if (strict) {
          EXPECT_EQ(r.found, r.events) << st::event_name(kind) << " noise " << noise << " spacing " << spacing
                                       << " missed: " << r.missed;
          EXPECT_EQ(r.unattributed, 0) << st::event_name(kind) << " noise " << noise << " spacing " << spacing
                                       << " false: " << r.false_ones;
        } else {
          loose_events += r.events;
          loose_errors += (r.events - r.found) + r.unattributed;
        }
        EXPECT_GT(r.mean_latency_s, 0.0);
        char line[200];
        std::snprintf(line, sizeof line, "%-6s %-6g %-8g %-6d %-6d %-7d %-6d %-6d %.1f / %.1f\n",
                      st::event_name(kind), noise, spacing, r.events, r.found, r.within_hop, r.extra,
                      r.unattributed, 1e3 * r.mean_latency_s, 1e3 * r.max_latency_s);
        table << line;
        total += r.events;
        total_within += r.within_hop;
        total_extra += r.extra;
        worst = std::max(worst, r.max_latency_s);
      }
    }
  }
  std::cout << table.str();
  std::cout << "first detection within one hop (32 ms) of the true onset: " << total_within << " / " << total
            << "; adjacent duplicate detections: " << total_extra << "; worst latency " << 1e3 * worst
            << " ms; sine bursts over -60 dBFS: " << loose_errors << " errors in " << loose_events << " events\n";
  ::testing::Test::RecordProperty("events", total);
  ::testing::Test::RecordProperty("first_detection_within_32ms", total_within);
  ::testing::Test::RecordProperty("adjacent_duplicates", total_extra);
  ::testing::Test::RecordProperty("worst_latency_ms", std::to_string(1e3 * worst));
  EXPECT_LE(loose_errors, loose_events / 100);
  // Detections are never early and at most two hops late (found at j0 or j0 + 1).
  EXPECT_LE(worst, 2.0 * 512 / 16000);
}
