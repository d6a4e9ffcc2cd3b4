// Frames per second of the off-screen renderer at 1280 x 720 (lib/render): the built-in scene
// (stand-in human as a skinned mesh, the G1 in capsules, floor grid, planar shadows), the same
// with the official G1 STL meshes (skipped without ../shared/data), and the whole video path
// (render + pipe to ffmpeg's libx264). A frame here is everything the video loop does per frame:
// skinning, robot FK, drawing both figures and their shadows, reading the frame back, the time
// code. The goal is >= 30 frames/s on 2 cores for the built-in scene.
// llvmpipe uses LP_NUM_THREADS threads (default: all cores).
#include <benchmark/benchmark.h>

#include <time.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "sh/body/model.h"
#include "sh/core/tool.h"
#include "sh/render/video.h"
#include "sh/robot/g1.h"
#include "sh/robot/load.h"

namespace {
namespace fs = std::filesystem;
namespace render = sh::render;

// CPU time of the whole process (all of llvmpipe's threads too), in seconds. On a shared
// machine the wall-clock rate depends on the other jobs; this does much less.
double process_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// A speaking-like clip: arms, spine and head moving (no data file needed).
sh::motion::Clip moving_clip(int frames) {
  sh::motion::Clip c;
  c.id = "bench";
  c.fps = 30;
  c.poses = sh::motion::RowMatrixXd::Zero(frames, 165);
  c.trans = sh::motion::RowMatrixXd::Zero(frames, 3);
  c.betas = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < frames; ++k) {
    const double t = k / 30.0;
    c.trans(k, 1) = 1.3;
    c.poses(k, 3 * 16 + 2) = -1.1 + 0.4 * std::sin(2.1 * t);
    c.poses(k, 3 * 17 + 2) = 1.1 + 0.4 * std::sin(1.7 * t);
    c.poses(k, 3 * 18 + 1) = -0.8 - 0.5 * std::sin(3 * t);
    c.poses(k, 3 * 19 + 1) = 0.8 + 0.5 * std::sin(2.5 * t);
    c.poses(k, 3 * 9 + 0) = 0.1 * std::sin(t);
    c.poses(k, 3 * 15 + 1) = 0.3 * std::sin(0.7 * t);
  }
  return c;
}

sh::retarget::RobotMotion moving_robot(const sh::robot::RobotModel& m, int frames) {
  sh::retarget::RobotMotion r;
  r.fps = 50;
  for (int k = 0; k < frames; ++k) {
    const double t = k / 50.0;
    sh::retarget::RobotFrame f;
    f.root_pos = m.base_pos0;
    f.root_rot = m.base_quat0;
    f.dof_pos = Eigen::VectorXd::Zero(m.nq());
    for (int j = 0; j < m.nq(); ++j) f.dof_pos[j] = 0.25 * std::sin(t + j);
    f.dof_vel = Eigen::VectorXd::Zero(m.nq());
    r.frames.push_back(f);
  }
  return r;
}

void run_frames(benchmark::State& state, const sh::robot::RobotModel& robot, bool shadows) {
  const auto clip = moving_clip(300);
  const auto motion = moving_robot(robot, 500);
  const render::HumanFigure hf = render::make_human_figure(sh::body::standin_body());
  const render::RobotFigure rf = render::make_robot_figure(robot);
  render::FrameOptions fo;  // 1280 x 720, front camera
  fo.shadows = shadows;
  render::Compositor comp(hf, rf, {render::Cell{"", &clip, &motion}}, fo);
  comp.render(0);  // shaders compiled
  int k = 0;
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    const render::Image& im = comp.render(k++ % comp.frames());
    benchmark::DoNotOptimize(im.bgra.data());
  }
  const double cpu_per_frame = (process_cpu_s() - cpu0) / std::max<double>(1, state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  // All threads' CPU per frame: 2 / this is the rate 2 free cores would give if the work
  // spread over both (llvmpipe rasterises on LP_NUM_THREADS threads; vertex work is serial).
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu_per_frame;
  state.counters["robot_triangles"] = rf.triangles;
  state.SetLabel(comp.renderer().info());
}

void BM_BuiltinScene_1280x720(benchmark::State& state) { run_frames(state, sh::robot::g1_model(), true); }
void BM_BuiltinScene_NoShadows_1280x720(benchmark::State& state) { run_frames(state, sh::robot::g1_model(), false); }

void BM_OfficialG1Meshes_1280x720(benchmark::State& state) {
  const std::string shared = sh::shared_dir();
  const fs::path xml = fs::path(shared) / "data/robots/unitree_g1/g1_29dof_rev_1_0.xml";
  if (shared.empty() || !fs::exists(xml)) {
    state.SkipWithError("needs ../shared/data/robots/unitree_g1 (shared data folder absent)");
    for (auto _ : state) {
    }
    return;
  }
  static const sh::robot::RobotModel model = sh::robot::load_mjcf(xml);
  run_frames(state, model, true);
}

// Rendering and encoding together (ffmpeg runs in its own process): 90 frames per iteration.
void BM_Video_1280x720_H264(benchmark::State& state) {
  const auto clip = moving_clip(90);
  const auto& robot = sh::robot::g1_model();
  const auto motion = moving_robot(robot, 150);
  const render::HumanFigure hf = render::make_human_figure(sh::body::standin_body());
  const render::RobotFigure rf = render::make_robot_figure(robot);
  render::Compositor comp(hf, rf, {render::Cell{"", &clip, &motion}});
  const fs::path out = fs::temp_directory_path() / ("sh-render-bench-" + std::to_string(::getpid()) + ".mp4");
  int frames = 0;
  for (auto _ : state) {
    const render::VideoStats s = render::render_video(comp, out);
    frames += s.frames;
  }
  std::error_code ec;
  fs::remove(out, ec);
  state.counters["fps"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_BuiltinScene_1280x720)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_BuiltinScene_NoShadows_1280x720)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_OfficialG1Meshes_1280x720)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_Video_1280x720_H264)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();


