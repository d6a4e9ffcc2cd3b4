// Throughput of the per-frame motion stages on the CPU: 333-d packing, resampling and FK.
#include <benchmark/benchmark.h>

#include <random>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/motion/frame333.h"
#include "sh/motion/resample.h"

namespace {

using sh::motion::RowMatrixXd;

// A plausible clip: small random joint rotations and a slow root walk.
void make_clip(int frames, RowMatrixXd* poses, RowMatrixXd* trans) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 0.3);
  *poses = RowMatrixXd(frames, sh::motion::kPoseDims);
  *trans = RowMatrixXd(frames, 3);
  for (int t = 0; t < frames; ++t) {
    for (int c = 0; c < sh::motion::kPoseDims; ++c) (*poses)(t, c) = n(rng);
    (*trans)(t, 0) = 0.001 * t;
    (*trans)(t, 1) = 1.0;
    (*trans)(t, 2) = -0.0005 * t;
  }
}

void BM_Encode333(benchmark::State& state) {
  RowMatrixXd poses, trans;
  make_clip(static_cast<int>(state.range(0)), &poses, &trans);
  for (auto _ : state) benchmark::DoNotOptimize(sh::motion::encode_frames(poses, trans));
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * state.range(0)),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Encode333)->Arg(128)->Arg(1906);

void BM_Decode333(benchmark::State& state) {
  RowMatrixXd poses, trans;
  make_clip(static_cast<int>(state.range(0)), &poses, &trans);
  const RowMatrixXd frames = sh::motion::encode_frames(poses, trans);
  for (auto _ : state) benchmark::DoNotOptimize(sh::motion::decode_frames(frames));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * state.range(0)),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Decode333)->Arg(128)->Arg(1906);

void BM_Resample30To50(benchmark::State& state) {
  RowMatrixXd poses, trans;
  make_clip(static_cast<int>(state.range(0)), &poses, &trans);
  for (auto _ : state) benchmark::DoNotOptimize(sh::motion::resample_axis_angle(poses, 30.0, 50.0));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * state.range(0)),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Resample30To50)->Arg(128)->Arg(1906);

void BM_StandinFK(benchmark::State& state) {
  RowMatrixXd poses, trans;
  make_clip(static_cast<int>(state.range(0)), &poses, &trans);
  const sh::body::BodyModel& model = sh::body::standin_body();
  const Eigen::VectorXd betas = Eigen::VectorXd::Zero(2);
  for (auto _ : state) benchmark::DoNotOptimize(sh::body::joint_positions(model, betas, poses, trans));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations() * state.range(0)),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StandinFK)->Arg(128)->Arg(1906);

}  // namespace


