// Precise onsets (onset_precise.h): every synthetic event found within one hop of its true
// sample, exactly once, and nothing else; the rate on real BEAT2 speech.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "audio_test_util.h"
#include "sh/audio/onset_precise.h"
#include "sh/io/wav.h"
#include "sh/testing/testing.h"

namespace sa = sh::audio;
namespace st = sh::audio::testing;

namespace {

constexpr int64_t kTolerance = 512;  // one hop, 32 ms

// Each true onset is matched to the detections within one hop of it; a detection matched to no
// event, or a second detection matched to the same event, is an error.
struct PreciseMatch {
  int events = 0, found = 0, duplicates = 0, false_ones = 0;
  double sum_abs_ms = 0.0, sum_ms = 0.0, max_abs_ms = 0.0;
  std::string detail;  // "missed t=..", "false t=.."

  void add(const PreciseMatch& o) {
    events += o.events;
    found += o.found;
    duplicates += o.duplicates;
    false_ones += o.false_ones;
    sum_abs_ms += o.sum_abs_ms;
    sum_ms += o.sum_ms;
    max_abs_ms = std::max(max_abs_ms, o.max_abs_ms);
  }
  double mean_abs_ms() const { return found ? sum_abs_ms / found : 0.0; }
  double mean_ms() const { return found ? sum_ms / found : 0.0; }
};

PreciseMatch match(const std::vector<int64_t>& truth, const std::vector<int64_t>& detected) {
  PreciseMatch m;
  m.events = static_cast<int>(truth.size());
  std::vector<int> claims(detected.size(), 0);
  for (int64_t s : truth) {
    int hits = 0;
    int64_t best = 0;
    for (size_t d = 0; d < detected.size(); ++d) {
      if (std::llabs(detected[d] - s) <= kTolerance) {
        if (hits == 0 || std::llabs(detected[d] - s) < std::llabs(best - s)) best = detected[d];
        ++hits;
        ++claims[d];
      }
    }
    if (hits == 0) {
      m.detail += "missed t=" + std::to_string(double(s) / st::kRate) + " ";
      continue;
    }
    ++m.found;
    m.duplicates += hits - 1;
    const double err_ms = 1e3 * double(best - s) / st::kRate;
    m.sum_ms += err_ms;
    m.sum_abs_ms += std::fabs(err_ms);
    m.max_abs_ms = std::max(m.max_abs_ms, std::fabs(err_ms));
  }
  for (size_t d = 0; d < detected.size(); ++d) {
    if (claims[d] == 0) {
      ++m.false_ones;
      m.detail += "false t=" + std::to_string(double(detected[d]) / st::kRate) + " ";
    }
  }
  return m;
}

void check_invariants(const sa::PreciseOnsets& p, const sa::PreciseOnsetOptions& o) {
  ASSERT_EQ(p.times.size(), p.samples.size());
  ASSERT_EQ(p.rise_db.size(), p.samples.size());
  ASSERT_EQ(p.frames.size(), p.samples.size());
  ASSERT_EQ(p.scanned.size(), p.samples.size());
  for (size_t i = 0; i < p.samples.size(); ++i) {
    ASSERT_DOUBLE_EQ(p.times[i], double(p.samples[i]) / p.sample_rate);
    ASSERT_GE(p.rise_db[i], o.min_rise_db);
    if (!p.scanned[i]) {
      ASSERT_TRUE(std::binary_search(p.librosa.frames.begin(), p.librosa.frames.end(), p.frames[i]));
    }
    // Refined into the search interval before the end of its frame's window (= frame * hop).
    ASSERT_LT(p.samples[i], int64_t(p.frames[i]) * 512);
    ASSERT_GE(p.samples[i], int64_t(p.frames[i] - o.search_hops) * 512);
    if (i > 0) {
      ASSERT_GE(double(p.samples[i] - p.samples[i - 1]), o.min_separation_s * p.sample_rate);
    }
  }
}

}  // namespace

TEST(AudioOnsetPrecise, StepAndClickAreTimedToTheSample) {
  // A power step (noise 40 dB louder from sample s on) and a decaying click: the change point is s.
  for (int64_t s : {int64_t(8000), int64_t(8191), int64_t(8192), int64_t(8193), int64_t(8700)}) {
    std::vector<float> step = st::noise_floor(24000, 1e-3, 3);
    const std::vector<float> loud = st::noise_floor(24000, 0.1, 4);
    for (int64_t i = s; i < 16000; ++i) step[i] = loud[i];
    const sa::PreciseOnsets p = sa::detect_onsets_precise(step, 16000);
    ASSERT_FALSE(p.samples.empty()) << s;
    EXPECT_EQ(p.samples.front(), s);
    // The step's end at 16000 is a fall, not an onset.
    EXPECT_EQ(p.samples.size(), 1u) << s;

    std::vector<float> click = st::noise_floor(24000, 1e-4, 5);
    std::mt19937 rng(6);
    st::add_event(&click, st::Event::kClick, s, 0.3, 0.0, &rng);
    const sa::PreciseOnsets q = sa::detect_onsets_precise(click, 16000);
    ASSERT_EQ(q.samples.size(), 1u) << s;
    EXPECT_NEAR(double(q.samples[0]), double(s), 2.0) << s;
    EXPECT_GT(q.rise_db[0], 40.0f);
    // librosa's own time for it is late, by up to two hops.
    ASSERT_FALSE(q.librosa.frames.empty());
    EXPECT_GT(int64_t(q.frames[0]) * 512, s);
  }
  // After digital silence the floor keeps the rise finite.
  std::vector<float> y(24000, 0.0f);
  std::mt19937 rng(7);
  st::add_event(&y, st::Event::kTone, 9000, 0.5, 440.0, &rng);
  const sa::PreciseOnsets p = sa::detect_onsets_precise(y, 16000);
  ASSERT_EQ(p.samples.size(), 1u);
  EXPECT_NEAR(double(p.samples[0]), 9000.0, 3.0);
  EXPECT_TRUE(std::isfinite(p.rise_db[0]));
}

TEST(AudioOnsetPrecise, MergesAdjacentDuplicatesOfOneSound) {
  // A plateau in the envelope makes librosa report frames j and j + 1 (pre_max 0); both refine
  // to the same rise and are kept once.
  const st::Stimulus s = st::make_stimulus(st::Event::kTone, 30.0, 0.4, 0.05, 0.8, 1e-4, 31);
  const sa::PreciseOnsets p = sa::detect_onsets_precise(s.samples, 16000);
  int adjacent = 0;
  for (size_t i = 1; i < p.librosa.frames.size(); ++i) adjacent += p.librosa.frames[i] == p.librosa.frames[i - 1] + 1;
  const PreciseMatch m = match(s.onsets, p.samples);
  std::cout << "librosa: " << p.librosa.frames.size() << " detections (" << adjacent << " adjacent pairs) for "
            << s.onsets.size() << " tones; precise: " << p.samples.size() << "\n";
  EXPECT_GT(adjacent, 0);  // the case exists in this stimulus
  EXPECT_EQ(m.found, m.events) << m.detail;
  EXPECT_EQ(m.duplicates, 0) << m.detail;
  EXPECT_EQ(m.false_ones, 0) << m.detail;

  // With no separation and no vetting, refine_onsets keeps what librosa gave (one per frame).
  sa::PreciseOnsetOptions raw;
  raw.min_separation_s = 0.0;
  raw.min_rise_db = -1e9;
  raw.scan_rise_db = HUGE_VAL;
  const sa::PreciseOnsets r = sa::refine_onsets(s.samples, p.librosa, raw);
  size_t refinable = 0;
  for (int j : p.librosa.frames) refinable += int64_t(j) * 512 > raw.rise_window;
  EXPECT_EQ(r.samples.size(), refinable);
}

TEST(AudioOnsetPrecise, ClipStartAndSilenceAreNotOnsets) {
  // A steady noise floor: librosa reports the clip's start against its zero padding; the precise
  // mode sees no rise there.
  for (double rms : {1e-4, 1e-3, 0.1}) {
    const std::vector<float> y = st::noise_floor(5 * 16000, rms, 8);
    const sa::PreciseOnsets p = sa::detect_onsets_precise(y, 16000);
    EXPECT_TRUE(p.samples.empty()) << rms << ": " << p.samples.size() << " onsets, first at "
                                   << (p.samples.empty() ? -1 : p.samples[0]);
  }
  EXPECT_TRUE(sa::detect_onsets_precise(std::vector<float>(32000, 0.0f), 16000).samples.empty());
  EXPECT_TRUE(sa::detect_onsets_precise({}, 16000).samples.empty());
}

TEST(AudioOnsetPrecise, RejectsBadInput) {
  std::vector<float> y(4000, 0.0f);
  EXPECT_THROW(sa::detect_onsets_precise(y, 0), std::invalid_argument);
  sa::PreciseOnsetOptions o;
  o.rise_window = 0;
  EXPECT_THROW(sa::detect_onsets_precise(y, 16000, o), std::invalid_argument);
  o = {};
  o.min_separation_s = -1.0;
  EXPECT_THROW(sa::detect_onsets_precise(y, 16000, o), std::invalid_argument);
  o = {};
  o.power_floor = 0.0;
  EXPECT_THROW(sa::detect_onsets_precise(y, 16000, o), std::invalid_argument);
  o = {};
  const sa::Onsets lib = sa::detect_onsets(y, 16000);
  o.detect.strength.mel.hop = 256;  // not the hop the detections were made with
  EXPECT_THROW(sa::refine_onsets(y, lib, o), std::invalid_argument);
  y[10] = std::nanf("");
  EXPECT_THROW(sa::detect_onsets_precise(y, 16000), std::invalid_argument);
}

// The check: clicks, noise bursts and tone bursts at spacings 0.15-1.1 s, amplitudes
// 0.05-0.8, over -80 and -60 dBFS floors, several seeds: every event found within one hop, once,
// and no false detection. The mean and worst timing error are printed and recorded.
TEST(AudioOnsetPrecise, SyntheticEventsWithinOneHop) {
  std::ostringstream table;
  table << "kind   noise  spacing  events found  dup  false  mean|err| / max|err| (ms)  mean err\n";
  PreciseMatch total;
  uint32_t seed = 500;
  const sa::PreciseOnsetOptions o;
  for (st::Event kind : {st::Event::kClick, st::Event::kBurst, st::Event::kTone}) {
    for (double noise : {1e-4, 1e-3}) {
      for (double spacing : {0.15, 0.25, 0.4, 0.7, 1.1}) {
        PreciseMatch row;
        for (int rep = 0; rep < 3; ++rep) {
          const st::Stimulus s = st::make_stimulus(kind, 20.0, spacing, 0.05, 0.8, noise, ++seed);
          const sa::PreciseOnsets p = sa::detect_onsets_precise(s.samples, st::kRate, o);
          check_invariants(p, o);
          const PreciseMatch m = match(s.onsets, p.samples);
          EXPECT_EQ(m.found, m.events) << st::event_name(kind) << " noise " << noise << " spacing " << spacing
                                       << " seed " << seed << ": " << m.detail;
          EXPECT_EQ(m.duplicates + m.false_ones, 0) << st::event_name(kind) << " noise " << noise << " spacing "
                                                    << spacing << " seed " << seed << ": " << m.detail;
          row.add(m);
        }
        char line[200];
        std::snprintf(line, sizeof line, "%-6s %-6g %-8g %-6d %-6d %-4d %-6d %.2f / %.2f                 %+.2f\n",
                      st::event_name(kind), noise, spacing, row.events, row.found, row.duplicates, row.false_ones,
                      row.mean_abs_ms(), row.max_abs_ms, row.mean_ms());
        table << line;
        total.add(row);
      }
    }
  }
  std::cout << table.str();
  std::cout << "precise onsets: " << total.found << " / " << total.events << " events within 32 ms, "
            << total.duplicates << " duplicates, " << total.false_ones << " false; timing error mean "
            << total.mean_abs_ms() << " ms (signed " << total.mean_ms() << " ms), max " << total.max_abs_ms
            << " ms\n";
  ::testing::Test::RecordProperty("events", total.events);
  ::testing::Test::RecordProperty("found_within_32ms", total.found);
  ::testing::Test::RecordProperty("mean_abs_error_ms", std::to_string(total.mean_abs_ms()));
  ::testing::Test::RecordProperty("max_abs_error_ms", std::to_string(total.max_abs_ms));
  EXPECT_EQ(total.found, total.events);
  EXPECT_LE(total.max_abs_ms, 32.0);
  // Far tighter than one hop on these sharp sounds: the change point is sample-accurate.
  EXPECT_LT(total.mean_abs_ms(), 2.0);
}

// 10 minutes of mixed clicks, bursts and tones over a -60 dBFS floor, detected in one call.
TEST(AudioOnsetPrecise, TenMinutesWithinOneHop) {
  const int64_t n = 600 * st::kRate;
  std::vector<float> y = st::noise_floor(n, 1e-3, 91);
  std::mt19937 rng(92);
  std::uniform_real_distribution<double> gap(0.15, 1.1), amp(0.05, 0.8), freq(300.0, 3000.0);
  std::uniform_int_distribution<int> kind(0, 2);
  std::vector<int64_t> truth;
  for (int64_t s = 8000; s < n - 8000; s += static_cast<int64_t>(gap(rng) * st::kRate)) {
    st::add_event(&y, static_cast<st::Event>(kind(rng)), s, amp(rng), freq(rng), &rng);
    truth.push_back(s);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const sa::PreciseOnsets p = sa::detect_onsets_precise(y, st::kRate);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  check_invariants(p, {});
  const PreciseMatch m = match(truth, p.samples);
  std::cout << "10 min: " << m.found << " / " << m.events << " events within 32 ms, " << m.duplicates
            << " duplicates, " << m.false_ones << " false; error mean " << m.mean_abs_ms() << " ms, max "
            << m.max_abs_ms << " ms; last event at " << double(truth.back()) / st::kRate << " s found at "
            << (p.samples.empty() ? -1.0 : p.times.back()) << " s; " << secs << " s to detect\n";
  ::testing::Test::RecordProperty("ten_min_max_abs_error_ms", std::to_string(m.max_abs_ms));
  EXPECT_EQ(m.found, m.events) << m.detail;
  EXPECT_EQ(m.duplicates + m.false_ones, 0) << m.detail;
  ASSERT_FALSE(p.samples.empty());
  EXPECT_LE(std::llabs(p.samples.back() - truth.back()), kTolerance);
}

namespace {

void report_rate(const std::string& name) {
  SH_REQUIRE_SHARED(path, "beat2-sample/" + name);
  const sh::io::Audio audio = sh::io::read_wav(path);
  ASSERT_EQ(audio.sample_rate, 16000) << name;
  const sa::PreciseOnsets p = sa::detect_onsets_precise(audio.samples, audio.sample_rate);
  const double seconds = audio.duration_s();
  int distinct = 0;  // librosa's detections with adjacent runs counted once
  const std::vector<int>& f = p.librosa.frames;
  for (size_t i = 0; i < f.size(); ++i) distinct += (i == 0 || f[i] != f[i - 1] + 1);
  double shift_ms = 0.0;  // how much earlier than librosa's frame time the precise time is
  for (size_t i = 0; i < p.samples.size(); ++i) shift_ms += 1e3 * (p.frames[i] * 512.0 - p.samples[i]) / 16000;
  if (!p.samples.empty()) shift_ms /= p.samples.size();
  std::vector<float> rises = p.rise_db;
  std::sort(rises.begin(), rises.end());
  const double median_rise = rises.empty() ? 0.0 : rises[rises.size() / 2];
  std::cout << name << ": " << seconds << " s; precise " << p.samples.size() << " onsets = "
            << p.samples.size() / seconds << " /s; librosa " << f.size() << " = " << f.size() / seconds
            << " /s (" << distinct / seconds << " /s runs counted once); precise times " << shift_ms
            << " ms before librosa's on average; median rise " << median_rise << " dB\n";
  ::testing::Test::RecordProperty("precise_onsets_per_second", std::to_string(p.samples.size() / seconds));
  // Syllable rates of read speech are 3-6 per second; pauses lower it. On speech, merging and
  // vetting remove far more than the energy scan adds.
  EXPECT_GE(p.samples.size() / seconds, 1.0) << name;
  EXPECT_LE(p.samples.size() / seconds, 6.0) << name;
  EXPECT_LE(p.samples.size(), f.size());
  EXPECT_GT(shift_ms, 0.0);
  EXPECT_LE(shift_ms, 3 * 32.0);
}

}  // namespace

TEST(AudioOnsetPrecise, Beat2RateScott1) { report_rate("2_scott_0_1_1.wav"); }
TEST(AudioOnsetPrecise, Beat2RateScott2) { report_rate("2_scott_0_2_2.wav"); }
TEST(AudioOnsetPrecise, Beat2RateScott3) { report_rate("2_scott_0_3_3.wav"); }
