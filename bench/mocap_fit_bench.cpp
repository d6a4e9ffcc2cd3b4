// Per-frame SMPL-X fitting speed: markers of the real BEAT2 clip through the stand-in and the
// Motive Baseline layout (2 mm noise), fitted at 30 fps with 1 and 2 threads. Goal: 100 frames
// per second or more on 2 cores (4 hours of capture at 30 fps in under 75 minutes).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>

#include "sh/body/forward.h"
#include "sh/datasets/beat2.h"
#include "sh/mocap/fit.h"
#include "sh/mocap/layout.h"

namespace {

struct Capture {
  sh::io::MarkerTrajectories markers;
  sh::mocap::SubjectFit subject;
  bool ok = false;
};

const Capture& capture() {
  static const Capture c = [] {
    Capture k;
    const char* shared = std::getenv("SH_SHARED_DIR");
    const std::filesystem::path clip_path =
        std::filesystem::path(shared ? shared : "../shared") / "data/beat2-sample/2_scott_0_1_1.npz";
    if (!std::filesystem::exists(clip_path)) return k;
    const sh::motion::Clip clip = sh::datasets::read_beat2_npz(clip_path);
    const int T = std::min(900, clip.frames());
    sh::motion::RowMatrixXd poses = clip.poses.topRows(T);
    poses.rightCols(sh::motion::kPoseDims - 66).setZero();
    const sh::mocap::MarkerLayout layout = sh::mocap::builtin_layout("motive-baseline");
    const Eigen::VectorXd betas = clip.betas.head(2);
    const sh::mocap::ResolvedLayout r = sh::mocap::resolve_layout(layout, sh::body::standin_body(), betas);
    k.markers.labels = r.names;
    k.markers.descriptions.assign(r.names.size(), "");
    k.markers.rate_hz = 30.0;
    k.markers.up_axis = 'y';
    k.markers.positions = sh::mocap::marker_positions(sh::body::standin_body(), betas, r, poses, clip.trans.topRows(T));
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 0.002);
    for (Eigen::Index i = 0; i < k.markers.positions.size(); ++i) k.markers.positions.data()[i] += noise(rng);
    k.subject = sh::mocap::fit_subject(sh::body::standin_body(), layout, k.markers);
    k.ok = true;
    return k;
  }();
  return c;
}

void BM_FitFrames(benchmark::State& state) {
  const Capture& c = capture();
  if (!c.ok) {
    state.SkipWithError("needs ../shared/data/beat2-sample/2_scott_0_1_1.npz (set SH_SHARED_DIR)");
    return;
  }
  sh::mocap::FitOptions o;
  o.threads = static_cast<int>(state.range(0));
  double frames = 0, seconds = 0, rms = 0;
  for (auto _ : state) {
    const sh::mocap::FrameFits f = sh::mocap::fit_frames(sh::body::standin_body(), c.subject, c.markers, o);
    frames += static_cast<double>(f.poses.rows());
    seconds += f.seconds;
    rms = f.rms_m;
  }
  const double fps = frames / seconds;
  state.counters["frames/s"] = fps;
  state.counters["marker_rms_mm"] = 1e3 * rms;
  state.counters["minutes_for_4h_at_30fps"] = 4.0 * 3600.0 * 30.0 / fps / 60.0;
}
BENCHMARK(BM_FitFrames)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_FitSubject(benchmark::State& state) {
  const Capture& c = capture();
  if (!c.ok) {
    state.SkipWithError("needs ../shared/data/beat2-sample/2_scott_0_1_1.npz (set SH_SHARED_DIR)");
    return;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(sh::mocap::fit_subject(sh::body::standin_body(), sh::mocap::builtin_layout("motive-baseline"), c.markers));
  }
}
BENCHMARK(BM_FitSubject)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
