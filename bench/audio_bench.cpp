// Speed of the audio front end on one minute of 16 kHz audio: the librosa-compatible onset
// envelope (STFT + mel + dB + flux), detection on top of it, and the per-motion-frame features.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "sh/audio/features.h"
#include "sh/audio/onset.h"

namespace {

// Speech-like test audio: a noise floor plus noise bursts at ~4 per second with random gaps.
std::vector<float> make_audio(double seconds) {
  const int sr = 16000;
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> gap(0.1, 0.4);
  std::vector<float> y(static_cast<size_t>(seconds * sr));
  for (auto& v : y) v = static_cast<float>(1e-3 * g(rng));
  for (double t = 0.2; t < seconds - 0.2; t += gap(rng)) {
    const size_t s = static_cast<size_t>(t * sr);
    for (size_t i = 0; i < 2400 && s + i < y.size(); ++i) y[s + i] += static_cast<float>(0.2 * g(rng) * std::exp(-double(i) / 600.0));
  }
  return y;
}

void set_rate(benchmark::State& state, double seconds) {
  state.counters["audio_s/s"] =
      benchmark::Counter(seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_OnsetStrength(benchmark::State& state) {
  const double seconds = static_cast<double>(state.range(0));
  const std::vector<float> y = make_audio(seconds);
  for (auto _ : state) benchmark::DoNotOptimize(sh::audio::onset_strength(y, 16000));
  set_rate(state, seconds);
}
BENCHMARK(BM_OnsetStrength)->Arg(60)->Unit(benchmark::kMillisecond);

void BM_DetectOnsets(benchmark::State& state) {
  const double seconds = static_cast<double>(state.range(0));
  const std::vector<float> y = make_audio(seconds);
  for (auto _ : state) benchmark::DoNotOptimize(sh::audio::detect_onsets(y, 16000));
  set_rate(state, seconds);
}
BENCHMARK(BM_DetectOnsets)->Arg(60)->Unit(benchmark::kMillisecond);

void BM_PeakPick(benchmark::State& state) {
  const std::vector<float> env = sh::audio::onset_strength(make_audio(60), 16000);
  const sh::audio::PeakPickOptions pick = sh::audio::librosa_peak_pick_options(16000, 512);
  for (auto _ : state) benchmark::DoNotOptimize(sh::audio::pick_onsets(env, pick));
}
BENCHMARK(BM_PeakPick)->Unit(benchmark::kMicrosecond);

void BM_FrameFeatures(benchmark::State& state) {
  const double seconds = static_cast<double>(state.range(0));
  const std::vector<float> y = make_audio(seconds);
  for (auto _ : state) benchmark::DoNotOptimize(sh::audio::frame_features(y, 16000));
  set_rate(state, seconds);
}
BENCHMARK(BM_FrameFeatures)->Arg(60)->Unit(benchmark::kMillisecond);

}  // namespace


