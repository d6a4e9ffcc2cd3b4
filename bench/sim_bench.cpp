// Cost of the simulated G1 loop, one core: a 500 Hz PD period of MuJoCo 2.2.2 (standing, feet
// in contact), one 50 Hz tick of the baseline controller and of the whole-body tracker (its QP
// included), and the closed loop on 10 s of arm-motion references with each, whose real-time
// factor is reported as a counter (issue 17's goal for the tracker on the realistic bench: >= 5
// on one core). `socialhumanoid sim` prints the same figure for any reference file.
// For scale: ~65 us per mj_step (implicit) / 32 us (Euler) on this VM (stack-feasibility.md 3).
#include <benchmark/benchmark.h>

#include <cmath>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/tsid.h"
#include "sh/control/wbc.h"
#include "sh/sim/simulator.h"

namespace {

using namespace sh;

control::ReferenceMotion arm_refs(const control::JointGains& g, double seconds) {
  const int T = static_cast<int>(seconds * 50);
  control::ReferenceMotion m;
  m.dof_pos.resize(T, 29);
  m.dof_vel.resize(T, 29);
  m.root_pos = motion::RowMatrixXd::Zero(T, 3);
  m.root_rot = motion::RowMatrixXd::Zero(T, 4);
  m.root_rot.col(0).setOnes();
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < 29; ++j) {
      const double a = g.group[j] == control::JointGroup::kArms ? 0.4 : 0.0, w = 2 * M_PI * (0.3 + 0.05 * j);
      m.dof_pos(t, j) = g.default_q[j] + a * std::sin(w * t / 50.0);
      m.dof_vel(t, j) = a * w * std::cos(w * t / 50.0);
    }
  return m;
}

void BM_PdPeriod(benchmark::State& st) {
  sim::Simulator sim;
  const control::JointGains g = control::g1_gains(sim.robot());
  control::WholeBodyController wbc(sim.robot(), g);
  sim.reset(g.default_q);
  control::ReferenceQueue q(g.default_q);
  const robot::MotorCommand cmd = control::action_to_command(g, wbc.act(sim.state(), q.tick()));
  long n = 0;
  for (auto _ : st) {
    sim.step(cmd);
    benchmark::DoNotOptimize(sim.state());
    if (++n % 2500 == 0) sim.reset(g.default_q);  // stay near standing
  }
}
BENCHMARK(BM_PdPeriod)->Unit(benchmark::kMicrosecond);

void BM_WbcTick(benchmark::State& st) {
  sim::Simulator sim;
  const control::JointGains g = control::g1_gains(sim.robot());
  control::WholeBodyController wbc(sim.robot(), g);
  sim.reset(g.default_q);
  control::ReferenceQueue q(g.default_q);
  const robot::LowState s = sim.state();
  const control::QueueOutput refs = q.tick();
  for (auto _ : st) benchmark::DoNotOptimize(wbc.act(s, refs));
}
BENCHMARK(BM_WbcTick)->Unit(benchmark::kMicrosecond);

void BM_ClosedLoop10s(benchmark::State& st) {
  sim::Simulator sim;
  const control::JointGains g = control::g1_gains(sim.robot());
  control::WholeBodyController wbc(sim.robot(), g);
  const control::ReferenceMotion refs = arm_refs(g, 10.0);
  control::RunOptions o;
  double rtf = 0, arms = 0;
  for (auto _ : st) {
    const control::RunResult r = control::run_closed_loop(sim, wbc, g, refs, o);
    rtf = r.real_time_factor;
    arms = r.tracking.at("arms").rms;
  }
  st.counters["real_time_factor"] = rtf;  // wall clock: lower on a shared machine
  st.counters["arm_rms_rad"] = arms;
}
BENCHMARK(BM_ClosedLoop10s)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_TsidTick(benchmark::State& st) {
  sim::Simulator sim(sim::SimOptions::realistic());
  const control::JointGains g = control::g1_gains(sim.robot());
  control::TsidController tsid(sim.robot(), g);
  sim.reset(g.default_q);
  control::ReferenceQueue q(g.default_q);
  const sim::LowState s = sim.state();
  const control::QueueOutput refs = q.tick();
  for (auto _ : st) benchmark::DoNotOptimize(tsid.command(s, refs, g));
  st.counters["qp_iterations"] = tsid.diagnostics().qp_iterations;
}
BENCHMARK(BM_TsidTick)->Unit(benchmark::kMicrosecond);

// The whole-body tracker on the realistic bench (1 kHz physics, friction, four-point feet, IMU
// noise, 2 ms latency): the real-time factor per CPU second of this thread.
void BM_ClosedLoopTsidRealistic10s(benchmark::State& st) {
  sim::Simulator sim(sim::SimOptions::realistic());
  const control::JointGains g = control::g1_gains(sim.robot());
  control::TsidController tsid(sim.robot(), g);
  const control::ReferenceMotion refs = arm_refs(g, 10.0);
  control::RunOptions o;
  double rtf = 0, arms = 0;
  for (auto _ : st) {
    const control::RunResult r = control::run_closed_loop(sim, tsid, g, refs, o);
    rtf = r.real_time_factor_cpu;
    arms = r.tracking.at("arms").rms;
  }
  st.counters["real_time_factor_cpu"] = rtf;
  st.counters["arm_rms_rad"] = arms;
}
BENCHMARK(BM_ClosedLoopTsidRealistic10s)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace


