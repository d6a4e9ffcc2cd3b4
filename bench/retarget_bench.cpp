// Retargeting speed on one core: one 128-frame window of the real BEAT2 clip (2_scott_0_1_1)
// to G1 references at 50 Hz (human FK, two-stage IK, resampling, smoothing, floor, velocity
// clamp). Goal (issue 4): <= 15 ms per window; the paper's GMR took 1.248 s.
//
//   build/bench/bench_retarget [--benchmark_filter=Window]
//
// BM_RetargetWindowCold: a fresh Retargeter per window (the first frame starts from the
// nominal pose, the hardest case). BM_RetargetWindowStreaming: the next window of a running
// stream (warm start from the previous window, as the generator's windows arrive).
// Without the shared data the window is a synthetic speaker (noted in the output label).
// ms/window is this thread's CPU time per window (one core; the Time column is wall time).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "sh/body/model.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/retarget/collision.h"
#include "sh/retarget/config.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace {

using sh::motion::RowMatrixXd;

struct Data {
  sh::motion::Clip clip;
  std::string label;
};

const Data& data() {
  static const Data d = [] {
    Data r;
    const std::string shared = sh::shared_dir();
    const std::filesystem::path p = std::filesystem::path(shared) / "data/beat2-sample/2_scott_0_1_1.npz";
    if (!shared.empty() && std::filesystem::exists(p)) {
      r.clip = sh::datasets::read_beat2_npz(p);
      r.label = "BEAT2 2_scott_0_1_1";
    } else {
      const int T = 512;
      r.clip.poses = RowMatrixXd::Zero(T, 165);
      r.clip.trans = RowMatrixXd::Zero(T, 3);
      r.clip.betas = Eigen::VectorXd::Zero(10);
      for (int t = 0; t < T; ++t) {
        for (int j = 1; j < 22; ++j) r.clip.poses(t, 3 * j) = 0.2 * std::sin(0.05 * t + j);
        r.clip.poses(t, 48 + 2) = -1.1;
        r.clip.poses(t, 51 + 2) = 1.1;
        r.clip.trans(t, 1) = 1.3;
      }
      r.label = "synthetic (shared data absent)";
    }
    return r;
  }();
  return d;
}

constexpr int kWindow = 128;

// This thread's CPU time [s]: the one-core figure, unaffected by other jobs on the machine.
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

void BM_RetargetWindowCold(benchmark::State& state) {
  const Data& d = data();
  const auto config = sh::retarget::load_config();
  const RowMatrixXd poses = d.clip.poses.middleRows(kWindow, kWindow);
  const RowMatrixXd trans = d.clip.trans.middleRows(kWindow, kWindow);
  double ms_total = 0;
  for (auto _ : state) {
    const auto t0 = cpu_now();
    sh::retarget::Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), d.clip.betas, config, 30.0);
    r.set_keep_ik_records(false);
    sh::retarget::RobotMotion out;
    r.push(poses, trans, &out);
    r.finish(&out);
    benchmark::DoNotOptimize(out.frames.data());
    ms_total += 1e3 * (cpu_now() - t0);
  }
  state.SetLabel(d.label);
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * kWindow), benchmark::Counter::kIsRate);
  state.counters["ms/window"] = ms_total / std::max<double>(1, state.iterations());
}
BENCHMARK(BM_RetargetWindowCold)->Unit(benchmark::kMillisecond);

void BM_RetargetWindowStreaming(benchmark::State& state) {
  const Data& d = data();
  const auto config = sh::retarget::load_config();
  const int windows = static_cast<int>(d.clip.poses.rows()) / kWindow;
  auto fresh = [&] {
    auto r = std::make_unique<sh::retarget::Retargeter>(sh::robot::g1_model(), sh::body::standin_body(),
                                                        d.clip.betas, config, 30.0);
    r->set_keep_ik_records(false);
    return r;
  };
  auto r = fresh();
  sh::retarget::RobotMotion out;
  int w = 0;
  double ms_total = 0;
  std::vector<RowMatrixXd> P, T;
  for (int i = 0; i < windows; ++i) {
    P.push_back(d.clip.poses.middleRows(i * kWindow, kWindow));
    T.push_back(d.clip.trans.middleRows(i * kWindow, kWindow));
  }
  for (auto _ : state) {
    if (w == windows) {  // start the clip again with a fresh stream (rarely, outside the timing)
      state.PauseTiming();
      r = fresh();
      w = 0;
      state.ResumeTiming();
    }
    out.frames.clear();
    const auto t0 = cpu_now();
    r->push(P[w], T[w], &out);
    ms_total += 1e3 * (cpu_now() - t0);
    ++w;
    benchmark::DoNotOptimize(out.frames.data());
  }
  state.SetLabel(d.label);
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * kWindow), benchmark::Counter::kIsRate);
  state.counters["ms/window"] = ms_total / std::max<double>(1, state.iterations());
}
BENCHMARK(BM_RetargetWindowStreaming)->Unit(benchmark::kMillisecond);

// The self-collision check of one robot pose (run per output frame by the tool's report).
void BM_SelfCollisionFrame(benchmark::State& state) {
  const auto& g1 = sh::robot::g1_model();
  sh::retarget::SelfCollision sc(g1);
  sh::robot::RobotData rd = sh::robot::make_data(g1);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(29);
  q[g1.joint_index("left_shoulder_roll_joint")] = 0.2;
  q[g1.joint_index("left_elbow_joint")] = 1.2;
  sh::robot::forward_kinematics(g1, g1.base_pos0, g1.base_quat0, q, &rd);
  for (auto _ : state) benchmark::DoNotOptimize(sc.check(rd));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SelfCollisionFrame)->Unit(benchmark::kMicrosecond);

}  // namespace


