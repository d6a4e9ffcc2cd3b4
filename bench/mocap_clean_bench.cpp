// Marker cleaning (sh/mocap/clean.h) of a 10-minute, 50-marker, 120 Hz synthetic capture: 2 mm
// noise, a few hundred gaps, two label swaps and two ghosts. Goal: under 10 s per capture on
// 2 cores; the counter s/capture is the figure to read. The stages are also timed on their own.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "sh/mocap/clean.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Capture {
  sh::io::MarkerTrajectories markers;
  std::vector<int> segment;
};

// 12 segments of 4 markers and one of 2, each a rigid body turning and sliding smoothly.
const Capture& capture() {
  static const Capture c = [] {
    const double rate = 120.0;
    const int frames = static_cast<int>(600 * rate);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> offset(-0.12, 0.12), phase(0.0, 2 * kPi), freq(0.1, 0.6);
    std::vector<int> sizes(12, 4);
    sizes.push_back(2);
    Capture out;
    std::vector<std::vector<Eigen::Vector3d>> shapes;
    std::vector<Eigen::Vector3d> phases, freqs;
    for (size_t s = 0; s < sizes.size(); ++s) {
      std::vector<Eigen::Vector3d> shape;
      for (int k = 0; k < sizes[s]; ++k) {
        shape.emplace_back(offset(rng), offset(rng), offset(rng));
        out.segment.push_back(static_cast<int>(s));
        out.markers.labels.push_back("S" + std::to_string(s) + "_" + std::to_string(k));
      }
      shapes.push_back(shape);
      phases.emplace_back(phase(rng), phase(rng), phase(rng));
      freqs.emplace_back(freq(rng), freq(rng), freq(rng));
    }
    const int markers = static_cast<int>(out.segment.size());
    out.markers.descriptions.assign(static_cast<size_t>(markers), "");
    out.markers.rate_hz = rate;
    out.markers.source_units = "mm";
    out.markers.positions.resize(frames, 3 * markers);
    std::normal_distribution<double> noise(0.0, 0.002);
    for (int t = 0; t < frames; ++t) {
      const double time = t / rate;
      int m = 0;
      for (size_t s = 0; s < sizes.size(); ++s) {
        const Eigen::Vector3d& f = freqs[s];
        const Eigen::Vector3d& p = phases[s];
        const Eigen::Vector3d centre(
            0.5 * (s % 4) + 0.3 * std::sin(2 * kPi * f(0) * time + p(0)),
            0.5 * static_cast<double>(s / 4) + 0.2 * std::sin(2 * kPi * f(1) * time + p(1)),
            1.0 + 0.2 * std::sin(2 * kPi * f(2) * time + p(2)));
        const Eigen::Matrix3d rotation =
            (Eigen::AngleAxisd(0.9 * std::sin(2 * kPi * f(1) * time + p(2)),
                               Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(0.6 * std::sin(2 * kPi * f(2) * time + p(0)),
                               Eigen::Vector3d::UnitX()))
                .toRotationMatrix();
        for (const Eigen::Vector3d& o : shapes[s]) {
          const Eigen::Vector3d x = centre + rotation * o;
          out.markers.set(t, m++, x + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
        }
      }
    }
    // About 3 % of the samples missing: 400 gaps of 2 to 80 frames.
    std::uniform_int_distribution<int> pick_marker(0, markers - 1), pick_start(0, frames - 100),
        pick_length(2, 80);
    for (int g = 0; g < 400; ++g) {
      const int m = pick_marker(rng), start = pick_start(rng), length = pick_length(rng);
      for (int t = start; t < start + length; ++t) out.markers.clear(t, m);
    }
    // Two swaps (across segments 0/1 and within segment 5) and two ghosts.
    auto exchange = [&](int a, int b, int first, int last) {
      for (int t = first; t <= last; ++t) {
        const Eigen::Vector3d pa = out.markers.at(t, a);
        out.markers.set(t, a, out.markers.at(t, b));
        out.markers.set(t, b, pa);
      }
    };
    exchange(1, 5, 10000, 10600);
    exchange(20, 21, 40000, 40300);
    for (int t = 20000; t < 20012; ++t)
      out.markers.set(t, 9, out.markers.at(t, 9) + Eigen::Vector3d(0.1, 0.1, 0));
    for (int t = 50000; t < 50030; ++t)
      out.markers.set(t, 30, out.markers.at(t, 30) + Eigen::Vector3d(0, 0.1, 0.1));
    return out;
  }();
  return c;
}

void BM_CleanCapture(benchmark::State& state) {
  const Capture& c = capture();
  sh::mocap::CleanReport report;
  for (auto _ : state) {
    state.PauseTiming();
    sh::io::MarkerTrajectories x = c.markers;
    state.ResumeTiming();
    report = sh::mocap::clean_markers(&x, c.segment);
    benchmark::DoNotOptimize(x.positions.data());
  }
  const double frames = static_cast<double>(c.markers.num_frames());
  state.counters["s/capture"] =
      benchmark::Counter(static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["frames/s"] = benchmark::Counter(frames * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
  state.counters["swaps"] = static_cast<double>(report.swaps.size());
  state.counters["ghost_runs"] = report.totals.ghost_runs;
  state.counters["gaps"] = report.totals.gaps_found;
  state.counters["gaps_left"] = report.totals.gaps_left;
}
BENCHMARK(BM_CleanCapture)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(3);

void BM_RepairSwaps(benchmark::State& state) {
  const Capture& c = capture();
  for (auto _ : state) {
    state.PauseTiming();
    sh::io::MarkerTrajectories x = c.markers;
    state.ResumeTiming();
    benchmark::DoNotOptimize(sh::mocap::repair_swaps(&x, c.segment));
  }
}
BENCHMARK(BM_RepairSwaps)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_FillGaps(benchmark::State& state) {
  const Capture& c = capture();
  for (auto _ : state) {
    state.PauseTiming();
    sh::io::MarkerTrajectories x = c.markers;
    state.ResumeTiming();
    benchmark::DoNotOptimize(sh::mocap::fill_gaps(&x, c.segment));
  }
}
BENCHMARK(BM_FillGaps)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Lowpass(benchmark::State& state) {
  const Capture& c = capture();
  for (auto _ : state) {
    state.PauseTiming();
    sh::io::MarkerTrajectories x = c.markers;
    state.ResumeTiming();
    benchmark::DoNotOptimize(sh::mocap::lowpass_markers(&x, {}));
  }
}
BENCHMARK(BM_Lowpass)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Resample120To30(benchmark::State& state) {
  const Capture& c = capture();
  for (auto _ : state) benchmark::DoNotOptimize(sh::mocap::resample_markers(c.markers, 30.0));
}
BENCHMARK(BM_Resample120To30)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
