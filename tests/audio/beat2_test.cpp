// Onsets of real BEAT2 speech (16 kHz): the rate must look like speech.
#include <gtest/gtest.h>

#include <iostream>
#include <string>

#include "sh/audio/onset.h"
#include "sh/io/wav.h"
#include "sh/testing/testing.h"

namespace sa = sh::audio;

namespace {

void check_rate(const std::string& name) {
  SH_REQUIRE_SHARED(path, "beat2-sample/" + name);
  const sh::io::Audio audio = sh::io::read_wav(path);
  ASSERT_EQ(audio.sample_rate, 16000) << name;
  const sa::Onsets o = sa::detect_onsets(audio.samples, audio.sample_rate);
  const double seconds = audio.duration_s();
  const double rate = o.frames.size() / seconds;
  // librosa reports a sound at two adjacent frames when pre_max = 0 (onset.h); counting runs of
  // adjacent frames once gives the number of distinct onsets.
  int distinct = 0;
  for (size_t i = 0; i < o.frames.size(); ++i) distinct += (i == 0 || o.frames[i] != o.frames[i - 1] + 1);
  // The BC metric analyses [2 s, end - 2 s) of the clip.
  std::vector<float> middle(audio.samples.begin() + 32000, audio.samples.end() - 32000);
  const sa::Onsets m = sa::detect_onsets(middle, 16000);
  const double middle_rate = m.frames.size() / (middle.size() / 16000.0);
  std::cout << name << ": " << seconds << " s, " << o.frames.size() << " onsets = " << rate << " /s ("
            << distinct / seconds << " /s distinct; BC window " << middle_rate << " /s)\n";
  ::testing::Test::RecordProperty("onsets_per_second", std::to_string(rate));
  ::testing::Test::RecordProperty("distinct_onsets_per_second", std::to_string(distinct / seconds));
  // Syllable rates of read speech are 3-6 per second; pauses lower it.
  EXPECT_GE(distinct / seconds, 1.0) << name;
  EXPECT_LE(distinct / seconds, 6.0) << name;
  EXPECT_LE(rate, 2.0 * 6.0) << name;
  EXPECT_GE(middle_rate, 1.0) << name;
}

}  // namespace

TEST(AudioBeat2, OnsetRateScott1) { check_rate("2_scott_0_1_1.wav"); }
TEST(AudioBeat2, OnsetRateScott2) { check_rate("2_scott_0_2_2.wav"); }
TEST(AudioBeat2, OnsetRateScott3) { check_rate("2_scott_0_3_3.wav"); }
