// lib/speech: espeak-ng in memory - voices, 16 kHz output, word timings, prosody, errors, threads.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sh/audio/onset_precise.h"
#include "sh/core/error.h"
#include "sh/speech/tts.h"

namespace {
using sh::speech::Prosody;
using sh::speech::Speech;
using sh::speech::SpeechOptions;
using sh::speech::synthesize;

double rms(const std::vector<float>& x, size_t a = 0, size_t b = SIZE_MAX) {
  b = std::min(b, x.size());
  double s = 0;
  for (size_t i = a; i < b; ++i) s += double(x[i]) * x[i];
  return b > a ? std::sqrt(s / double(b - a)) : 0.0;
}

// Median F0 (Hz) over voiced 40 ms frames, by autocorrelation over lags for 60..400 Hz.
double median_f0(const std::vector<float>& x, int rate) {
  const int n = rate / 25, lo = rate / 400, hi = rate / 60;
  const double loud = 0.3 * rms(x);
  std::vector<double> f0;
  for (size_t a = 0; a + n + hi < x.size(); a += n) {
    if (rms(x, a, a + n) < loud) continue;
    double e0 = 0;
    for (int i = 0; i < n; ++i) e0 += double(x[a + i]) * x[a + i];
    double best = 0;
    int best_lag = 0;
    for (int lag = lo; lag <= hi; ++lag) {
      double c = 0;
      for (int i = 0; i < n; ++i) c += double(x[a + i]) * x[a + i + lag];
      if (c > best) best = c, best_lag = lag;
    }
    if (best_lag > 0 && best > 0.5 * e0) f0.push_back(double(rate) / best_lag);
  }
  if (f0.empty()) return 0;
  std::nth_element(f0.begin(), f0.begin() + f0.size() / 2, f0.end());
  return f0[f0.size() / 2];
}

Speech say(const std::string& text, const std::string& voice, Prosody p = {}) {
  SpeechOptions o;
  o.voice = voice;
  o.prosody = p;
  return synthesize(text, o);
}

TEST(Speech, ListsVoicesInSeveralLanguagesAndVariants) {
  const auto voices = sh::speech::list_voices();
  const auto variants = sh::speech::list_variants();
  std::printf("espeak-ng %s: %zu language voices, %zu variants\n", sh::speech::espeak_version().c_str(),
              voices.size(), variants.size());
  for (const char* v : {"en-us", "en-gb", "de", "fr-fr", "es", "it", "pt-br", "nl"}) {
    EXPECT_TRUE(sh::speech::has_voice(v)) << v;
  }
  for (const char* v : {"en-us+m3", "en-gb+f3", "de+f2", "es+Alex", "EN-US+M3"}) EXPECT_TRUE(sh::speech::has_voice(v)) << v;
  EXPECT_FALSE(sh::speech::has_voice("xx-nope"));
  EXPECT_FALSE(sh::speech::has_voice("en-us+nope"));
  for (const auto& v : voices) EXPECT_NE(v.identifier.rfind("mb/", 0), 0u) << v.identifier << " needs mbrola";
  EXPECT_GE(voices.size(), 50u);
  EXPECT_GE(variants.size(), 10u);
}

TEST(Speech, Synthesizes16kMonoWithWordTimings) {
  const std::string text = "Hello there, my dear friend. How are you today?";
  const Speech s = say(text, "en-us");
  const double dur = s.audio.duration_s();
  std::printf("%zu samples at %d Hz (%.2f s, espeak rate %d), %zu words\n", s.audio.samples.size(),
              s.audio.sample_rate, dur, s.native_sample_rate, s.words.size());
  EXPECT_EQ(s.audio.sample_rate, 16000);
  EXPECT_EQ(s.native_sample_rate, 22050);
  EXPECT_GT(dur, 1.5);
  EXPECT_LT(dur, 6.0);
  EXPECT_GT(rms(s.audio.samples), 0.01);
  const std::vector<std::string> want = {"Hello", "there", "my", "dear", "friend", "How", "are", "you", "today"};
  ASSERT_EQ(s.words.size(), want.size());
  const auto onsets = sh::audio::detect_onsets_precise(s.audio.samples, 16000);
  int near = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(s.words[i].word, want[i]);
    if (i > 0) {
      EXPECT_GT(s.words[i].time_s, s.words[i - 1].time_s);
    }
    EXPECT_EQ(s.words[i].sample, std::llround(s.words[i].time_s * 16000));
    EXPECT_LT(s.words[i].sample, static_cast<int64_t>(s.audio.samples.size()));
    double best = 1e9;
    for (double t : onsets.times) best = std::min(best, std::abs(t - s.words[i].time_s));
    near += best < 0.06;
    std::printf("  %-7s %.3f s  nearest onset %+.0f ms\n", want[i].c_str(), s.words[i].time_s, 1000 * best);
  }
  // espeak's word events are where the word's phonemes start; most words start with an onset.
  EXPECT_GE(near, 5) << "words with a detected onset within 60 ms";
  // Words are where the sound is: the 200 ms after the last word's start are louder than silence.
  const size_t w = static_cast<size_t>(s.words.back().sample);
  EXPECT_GT(rms(s.audio.samples, w, w + 3200), 0.02);
}

TEST(Speech, ProsodyIsSetPerCall) {
  const std::string text = "The library is near the river, two streets away from the station.";
  Prosody slow, fast;
  slow.rate_wpm = 110;
  fast.rate_wpm = 300;
  const double d_slow = say(text, "en-us", slow).audio.duration_s(), d_fast = say(text, "en-us", fast).audio.duration_s();
  Prosody low, high;
  low.pitch = 15;
  high.pitch = 90;
  const double f_low = median_f0(say(text, "en-us", low).audio.samples, 16000);
  const double f_high = median_f0(say(text, "en-us", high).audio.samples, 16000);
  Prosody quiet, loud;
  quiet.volume = 40;
  loud.volume = 160;
  const double r_quiet = rms(say(text, "en-us", quiet).audio.samples), r_loud = rms(say(text, "en-us", loud).audio.samples);
  Prosody flat, wide;
  flat.pitch_range = 0;
  wide.pitch_range = 100;
  std::printf("rate 110 -> %.2f s, 300 -> %.2f s; pitch 15 -> %.0f Hz, 90 -> %.0f Hz; volume 40 -> rms %.4f, "
              "160 -> %.4f\n", d_slow, d_fast, f_low, f_high, r_quiet, r_loud);
  EXPECT_GT(d_slow / d_fast, 1.8);
  EXPECT_GT(f_high / f_low, 1.3);
  EXPECT_GT(r_loud / r_quiet, 2.0);
  // The previous call's settings do not leak: default prosody again gives the default result.
  const Speech a = say(text, "en-us");
  say(text, "de+f3", fast);
  const Speech b = say(text, "en-us");
  EXPECT_EQ(a.audio.samples, b.audio.samples);
  EXPECT_NE(say(text, "en-us", flat).audio.samples, say(text, "en-us", wide).audio.samples);
}

TEST(Speech, VoicesAndLanguagesSoundDifferent) {
  const double f_m = median_f0(say("How are you today, my friend?", "en-us+m3").audio.samples, 16000);
  const double f_f = median_f0(say("How are you today, my friend?", "en-us+f3").audio.samples, 16000);
  std::printf("en-us+m3 %.0f Hz, en-us+f3 %.0f Hz\n", f_m, f_f);
  EXPECT_GT(f_f / f_m, 1.3);
  const Speech de = say("Guten Morgen, wie geht es dir heute?", "de");
  const Speech fr = say("Bonjour, comment allez-vous aujourd'hui?", "fr-fr");
  const Speech es = say("Buenos dias, como estas hoy?", "es");
  for (const Speech* s : {&de, &fr, &es}) {
    EXPECT_GT(s->audio.duration_s(), 1.0);
    EXPECT_GE(s->words.size(), 4u);
  }
}

TEST(Speech, BadInputIsAClearError) {
  auto problem = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const sh::Error& e) {
      EXPECT_EQ(e.path(), "espeak-ng");
      return e.problem();
    }
    return "(no error)";
  };
  EXPECT_NE(problem([] { say("hello", "xx-nope"); }).find("unknown voice 'xx-nope'"), std::string::npos);
  EXPECT_NE(problem([] { say("hello", "en-us+nope"); }).find("unknown voice variant 'nope'"), std::string::npos);
  Prosody p;
  p.rate_wpm = 20;
  EXPECT_NE(problem([&] { say("hello", "en-us", p); }).find("rate 20 is outside 80 .. 450"), std::string::npos);
  p = {};
  p.pitch = 101;
  EXPECT_NE(problem([&] { say("hello", "en-us", p); }).find("pitch 101"), std::string::npos);
  p = {};
  p.volume = -1;
  EXPECT_NE(problem([&] { say("hello", "en-us", p); }).find("volume -1"), std::string::npos);
  EXPECT_NE(problem([] { say("  \n", "en-us"); }).find("empty text"), std::string::npos);
}

TEST(Speech, ParallelThreadsGetTheirOwnSettingsAndRepeatableSamples) {
  const std::string text = "First we check the numbers, then we write the summary.";
  const std::vector<std::string> voices = {"en-us+m3", "en-gb+f3", "de+m2", "es+f2"};
  std::vector<Speech> serial;
  for (const auto& v : voices) serial.push_back(say(text, v));
  std::vector<std::vector<Speech>> parallel(voices.size());
  std::vector<std::thread> threads;
  for (size_t i = 0; i < voices.size(); ++i) {
    threads.emplace_back([&, i] {
      for (int k = 0; k < 3; ++k) parallel[i].push_back(say(text, voices[i]));
    });
  }
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < voices.size(); ++i) {
    for (const Speech& s : parallel[i]) {
      EXPECT_EQ(s.audio.samples, serial[i].audio.samples) << voices[i];
      EXPECT_EQ(s.voice, serial[i].voice);
    }
  }
  EXPECT_NE(serial[0].audio.samples, serial[1].audio.samples);
}

}  // namespace
