// The closed loop on the simulated G1: standing and tracking without falling (own arm-motion
// references and the retargeted real BEAT2 clip), and fault injection: each fault ends in
// damping within one 20 ms control period and no command outside the joint limits is sent.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/tsid.h"
#include "sh/control/wbc.h"
#include "sh/robot/g1.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::control {
namespace {

constexpr double kControlPeriod = 0.02;

struct Rig {
  sim::Simulator sim;
  JointGains gains = g1_gains(sim.robot());
  WholeBodyController wbc{sim.robot(), gains};
};

void print(const char* label, const RunResult& r) {
  std::printf("[%s] sim %.1f s, wall %.2f s, real-time factor %.1f (%.1f per CPU s); RMS arms %.4f waist %.4f legs %.4f rad; "
              "drift %.3f m; fell %d; damping %.2f s (fault %s at %.3f s, injected %.3f s, first damping "
              "command %.3f s); commands %ld, outside limits %ld\n",
              label, r.sim_time_s, r.wall_time_s, r.real_time_factor, r.real_time_factor_cpu, r.tracking.at("arms").rms,
              r.tracking.at("waist").rms, r.tracking.at("legs").rms, r.root_drift_m, r.fell ? 1 : 0,
              r.damping_time_s, fault_name(r.fault), r.fault_time_s, r.injection_time_s, r.first_damping_command_s,
              r.commands_sent, r.commands_outside_limits);
}

TEST(ClosedLoop, StandsAndTracksArmMotion) {
  Rig rig;
  const ReferenceMotion refs = testing::arm_motion(rig.gains, 12.0);
  const RunResult r = run_closed_loop(rig.sim, rig.wbc, rig.gains, refs, RunOptions{});
  print("arm motion 12 s", r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_EQ(r.damping_time_s, 0.0);
  EXPECT_LT(r.tracking.at("arms").rms, 0.1);
  EXPECT_GT(r.tracking.at("arms").samples, 14L * 500);  // 14 arm joints, > 10 s active
  EXPECT_LT(r.root_drift_max_m, 0.1);
  EXPECT_GT(r.min_base_height_m, 0.65);
  EXPECT_EQ(r.commands_outside_limits, 0);
  EXPECT_EQ(r.commands_sent, r.pd_steps);
  EXPECT_EQ(r.control_ticks * 10, r.pd_steps);  // 500 Hz commands, 50 Hz control
  EXPECT_EQ(r.mujoco_warnings, 0);
  EXPECT_EQ(r.queue_jumps, 0);  // chunks delivered just in time: nothing skipped
}

TEST(ClosedLoop, WithoutBalanceTheSamePdStackFalls) {
  // The balance law is what keeps it up: zero CoM gains and no ground wrench -> the default
  // standing pose alone, whose ankle stiffness is below the pendulum's toppling stiffness.
  struct PostureOnly : Controller {
    std::string name() const override { return "posture"; }
    Eigen::VectorXd act(const robot::LowState&, const QueueOutput&) override { return Eigen::VectorXd::Zero(29); }
  } posture;
  sim::Simulator sim;
  const JointGains gains = g1_gains(sim.robot());
  RunOptions o;
  o.settle_s = 3.0;
  const RunResult r = run_closed_loop(sim, posture, gains, testing::arm_motion(gains, 1.0), o);
  print("posture only", r);
  EXPECT_EQ(r.fault, Fault::kFall);
}

TEST(ClosedLoop, RetargetedBeat2ClipRunsWithoutAFall) {
  SH_REQUIRE_SHARED(clip_path, "beat2-sample/2_scott_0_1_1.npz");
  Rig rig;
  const ReferenceMotion refs = testing::retargeted_beat2(clip_path, sh::testing::temp_dir("control_beat2"));
  ASSERT_GT(refs.frames(), 3000);  // 63 s at 50 Hz
  const RunResult r = run_closed_loop(rig.sim, rig.wbc, rig.gains, refs, RunOptions{});
  print("BEAT2 2_scott_0_1_1", r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_LT(r.tracking.at("arms").rms, 0.1);
  EXPECT_LT(r.max_tilt_rad, 0.3);
  EXPECT_EQ(r.queue_jumps, 0);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

TEST(ClosedLoop, OfficialMjcfStandsAndTracks) {
  SH_REQUIRE_SHARED(xml, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  sim::SimOptions so;
  so.model = xml.string();
  sim::Simulator sim(so);  // the official file, adapted at load time, mesh collisions with the floor
  const JointGains gains = g1_gains(sim.robot());
  WholeBodyController wbc(sim.robot(), gains);
  const RunResult r = run_closed_loop(sim, wbc, gains, testing::arm_motion(gains, 5.0), RunOptions{});
  print("official MJCF, arm motion 5 s", r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_LT(r.tracking.at("arms").rms, 0.1);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

// Fault injection: run with the injection, check damping started within one control period.
RunResult inject(const Injection& inj, double seconds = 4.0) {
  Rig rig;
  RunOptions o;
  o.inject = inj;
  o.tail_s = 0.5;
  return run_closed_loop(rig.sim, rig.wbc, rig.gains, testing::arm_motion(rig.gains, seconds), o);
}

void expect_damping_within_one_period(const RunResult& r, Fault expected, double from) {
  EXPECT_EQ(r.fault, expected) << r.fault_detail;
  ASSERT_GE(from, 0);
  ASSERT_GE(r.first_damping_command_s, 0);
  EXPECT_GE(r.first_damping_command_s, from);
  EXPECT_LE(r.first_damping_command_s - from, kControlPeriod);
  EXPECT_GT(r.damping_time_s, 0.0);
}

TEST(FaultInjection, StateUpdatesStop) {
  Injection inj;
  inj.stale_state_at_s = 2.0;
  const RunResult r = inject(inj);
  print("stale state", r);
  expect_damping_within_one_period(r, Fault::kStaleState, r.injection_time_s);
  EXPECT_EQ(r.commands_outside_limits, 0);  // counted before the clamp
}

TEST(FaultInjection, JointSpeedSpike) {
  Injection inj;
  inj.speed_spike_at_s = 2.0;
  const RunResult r = inject(inj);
  print("joint speed spike", r);
  expect_damping_within_one_period(r, Fault::kJointSpeed, r.injection_time_s);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

TEST(FaultInjection, NanInTheReferences) {
  Injection inj;
  inj.nan_reference_at_s = 2.0;
  const RunResult r = inject(inj);
  print("NaN reference", r);
  expect_damping_within_one_period(r, Fault::kNonFiniteReference, r.injection_time_s);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

TEST(FaultInjection, PushThatTopplesTheRobot) {
  Injection inj;
  inj.push_at_s = 2.0;
  inj.push_force = Eigen::Vector3d(0, 250, 0);  // sideways on the torso, 0.3 s
  const RunResult r = inject(inj);
  print("toppling push", r);
  EXPECT_GE(r.tilt_exceeded_s, 2.0);  // it really toppled
  expect_damping_within_one_period(r, Fault::kFall, r.tilt_exceeded_s);
  EXPECT_TRUE(r.fell);  // and, limp in damping, ends on the floor
}

TEST(FaultInjection, ModestPushIsAbsorbed) {
  Injection inj;
  inj.push_at_s = 2.0;
  inj.push_force = Eigen::Vector3d(40, 0, 0);
  inj.push_duration_s = 0.2;
  const RunResult r = inject(inj);
  print("modest push", r);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_FALSE(r.fell);
}

TEST(FaultInjection, ReferenceFarOutsideTheJointRange) {
  Rig rig;
  ReferenceMotion refs = testing::arm_motion(rig.gains, 3.0);
  for (int t = 100; t < refs.frames(); ++t) refs.dof_pos(t, 18) = 3.5;  // left elbow, range [-1.05, 2.09]
  RunOptions o;
  const RunResult r = run_closed_loop(rig.sim, rig.wbc, rig.gains, refs, o);
  print("out-of-range reference", r);
  EXPECT_EQ(r.fault, Fault::kReferenceOutOfRange) << r.fault_detail;
  EXPECT_EQ(r.commands_outside_limits, 0);
}

// Both shoulder rolls raised to their hardware limits (left 2.2515, right -2.2515) and held for
// 5 s: a legitimate gesture. Gravity feed-forward puts the baseline's composed target past the
// range; neither controller may latch damping.
ReferenceMotion shoulders_at_their_limits(const JointGains& gains, const robot::RobotModel& model) {
  ReferenceMotion m = testing::arm_motion(gains, 8.0, 0.0);
  const int left = model.joint_index("left_shoulder_roll_joint"), right = model.joint_index("right_shoulder_roll_joint");
  for (int t = 0; t < m.frames(); ++t) {
    const double s = std::clamp(std::min(t / 50.0, (m.frames() - 1 - t) / 50.0), 0.0, 1.0);  // 1 s ramps
    m.dof_pos(t, left) = gains.default_q[left] + s * (model.joints[left].upper - gains.default_q[left]);
    m.dof_pos(t, right) = gains.default_q[right] + s * (model.joints[right].lower - gains.default_q[right]);
  }
  m.dof_vel.setZero();
  for (int t = 1; t + 1 < m.frames(); ++t) m.dof_vel.row(t) = (m.dof_pos.row(t + 1) - m.dof_pos.row(t - 1)) * 25.0;
  return m;
}

TEST(Safety, ShoulderRollsHeldAtTheirLimitsDoNotLatchDamping) {
  Rig rig;
  const ReferenceMotion refs = shoulders_at_their_limits(rig.gains, rig.sim.robot());
  const RunResult base = run_closed_loop(rig.sim, rig.wbc, rig.gains, refs, RunOptions{});
  print("shoulder rolls at their limits, baseline", base);
  EXPECT_EQ(base.fault, Fault::kNone) << base.fault_detail;
  EXPECT_EQ(base.damping_time_s, 0.0);
  EXPECT_FALSE(base.fell);
  EXPECT_GT(base.commands_outside_limits, 0);  // its folded-in gravity target does leave the range (clamped)

  sim::Simulator sim(sim::SimOptions::realistic());
  TsidController tsid(sim.robot(), rig.gains);
  const RunResult r = run_closed_loop(sim, tsid, rig.gains, refs, RunOptions{});
  print("shoulder rolls at their limits, whole-body tracker", r);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_EQ(r.damping_time_s, 0.0);
  EXPECT_FALSE(r.fell);
}

TEST(Safety, CommandsOutsideTheLimitsAreCountedBeforeTheClamp) {
  // A controller that holds the standing pose but asks for the waist roll 0.05 rad past its
  // upper limit: every such command is counted, and the clamp keeps what is sent in range.
  struct PastTheLimits : Controller {
    const robot::RobotModel& model;
    explicit PastTheLimits(const robot::RobotModel& m) : model(m) {}
    std::string name() const override { return "past-the-limits"; }
    robot::MotorCommand command(const robot::LowState& s, const QueueOutput&, const JointGains& g) override {
      robot::MotorCommand c = action_to_command(g, Eigen::VectorXd::Zero(model.nq()));
      const int j = model.joint_index("waist_roll_joint");
      c.q[j] = model.joints[j].upper + 0.05;
      (void)s;
      return c;
    }
  };
  Rig rig;
  PastTheLimits bad(rig.sim.robot());
  RunOptions o;
  o.settle_s = 0.2;
  o.tail_s = 0.2;
  const RunResult r = run_closed_loop(rig.sim, bad, rig.gains, testing::arm_motion(rig.gains, 0.5), o);
  print("targets past the limits", r);
  EXPECT_GT(r.commands_outside_limits, 200);  // every command until the PD stack alone topples
  EXPECT_GE(r.guard_clamps, r.commands_outside_limits);
}

TEST(FaultInjection, ControllerStopsProducingCommands) {
  Injection inj;
  inj.controller_stall_at_s = 2.0;
  const RunResult r = inject(inj);
  print("controller stall", r);
  EXPECT_EQ(r.fault, Fault::kStaleCommand) << r.fault_detail;
  ASSERT_GE(r.first_damping_command_s, 0);
  // The last command was computed at the tick before the stall; the watchdog allows 0.06 s.
  EXPECT_LE(r.first_damping_command_s - r.injection_time_s, 0.06 + kControlPeriod);
}

TEST(FaultInjection, EstopEndsInDampingAtOnce) {
  Injection inj;
  inj.estop_at_s = 2.0;
  const RunResult r = inject(inj);
  print("e-stop", r);
  expect_damping_within_one_period(r, Fault::kEstop, r.injection_time_s);
}

// The same faults end in damping within one control period under the whole-body tracker on the
// realistic bench (the simulator keeps its tight state-age threshold).
class TrackerFaults : public ::testing::TestWithParam<int> {};

TEST_P(TrackerFaults, EndInDampingWithinOnePeriod) {
  sim::Simulator sim(sim::SimOptions::realistic());
  const JointGains gains = g1_gains(sim.robot());
  TsidController tsid(sim.robot(), gains);
  RunOptions o;
  o.tail_s = 0.5;
  Fault expected = Fault::kNone;
  switch (GetParam()) {
    case 0: o.inject.stale_state_at_s = 2.0; expected = Fault::kStaleState; break;
    case 1: o.inject.speed_spike_at_s = 2.0; expected = Fault::kJointSpeed; break;
    case 2: o.inject.nan_reference_at_s = 2.0; expected = Fault::kNonFiniteReference; break;
    case 3:  // the tracker fights the push with fast joints: widen the speed check so the fall trips
      o.inject.push_at_s = 2.0;
      o.inject.push_force = Eigen::Vector3d(0, 250, 0);
      o.safety.velocity_factor = 10;
      expected = Fault::kFall;
      break;
  }
  const RunResult r = run_closed_loop(sim, tsid, gains, testing::arm_motion(gains, 4.0), o);
  print(("whole-body tracker, fault " + std::to_string(GetParam())).c_str(), r);
  const double from = expected == Fault::kFall ? r.tilt_exceeded_s : r.injection_time_s;
  // A 2 ms-old state: the fault is seen one latency later than it happened.
  expect_damping_within_one_period(r, expected, from);
}
INSTANTIATE_TEST_SUITE_P(StaleSpikeNanFall, TrackerFaults, ::testing::Values(0, 1, 2, 3));

}  // namespace
}  // namespace sh::control
