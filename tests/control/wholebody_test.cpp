// The whole-body tracker (tsid.h) on the realistic simulator: it tracks legs, waist, arms and
// the pelvis height of the retargeted real BEAT2 clip, withstands pushes and model errors while
// gesturing, executes leg motion that keeps the CoM over the feet and modifies what would not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/tsid.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::control {
namespace {

void print(const char* label, const RunResult& r) {
  std::printf("[%s] sim %.1f s, real-time factor %.1f (%.1f per CPU s); RMS arms %.4f waist %.4f legs %.4f rad, "
              "pelvis height %.4f m (max %.4f); drift %.3f m; max tilt %.3f; fell %d; fault %s; outside limits %ld\n",
              label, r.sim_time_s, r.real_time_factor, r.real_time_factor_cpu, r.tracking.at("arms").rms,
              r.tracking.at("waist").rms, r.tracking.at("legs").rms, r.pelvis_height_rms_m, r.pelvis_height_max_m,
              r.root_drift_m, r.max_tilt_rad, r.fell ? 1 : 0, fault_name(r.fault), r.commands_outside_limits);
}

RunResult run_realistic(const ReferenceMotion& refs, const sim::SimOptions& so, const RunOptions& o = {}) {
  sim::Simulator sim(so);
  const JointGains gains = g1_gains(sim.robot());
  TsidController tsid(sim.robot(), gains);
  return run_closed_loop(sim, tsid, gains, refs, o);
}

// The reference as lib/retarget writes it: root height from FK of the standing feet.
ReferenceMotion with_root(ReferenceMotion m) {
  const robot::RobotModel& model = robot::g1_model();
  robot::RobotData data = robot::make_data(model);
  const int foot = model.body_index(robot::kG1FootBodies[0]);
  for (int t = 0; t < m.frames(); ++t) {
    const motion::Quat q = m.root_rot.row(t).transpose();
    robot::forward_kinematics(model, Eigen::Vector3d::Zero(), q, m.dof_pos.row(t).transpose(), &data);
    const double sole = (data.xpos[foot] + data.xmat[foot] * robot::kG1SoleCentre).z();
    m.root_pos(t, 2) = -sole;
  }
  return m;
}

TEST(WholeBody, TracksTheRetargetedBeat2ClipOnTheRealisticSimulator) {
  SH_REQUIRE_SHARED(clip_path, "beat2-sample/2_scott_0_1_1.npz");
  const ReferenceMotion refs = testing::retargeted_beat2(clip_path, sh::testing::temp_dir("wholebody_beat2"));
  const RunResult r = run_realistic(refs, sim::SimOptions::realistic());
  print("BEAT2 2_scott_0_1_1, realistic", r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_LT(r.tracking.at("waist").rms, 0.06);
  EXPECT_LT(r.tracking.at("arms").rms, 0.05);
  // The speaker walks about, and the reference stands on tilted feet far apart (measured: soles
  // 0.24 rad RMS from flat, 0.23-0.83 m apart): from flat, planted feet its leg angles and the
  // pelvis height cannot be followed. Measured legs 0.24 rad and 2.6 cm; these bounds catch a
  // regression.
  const ReferenceStance stance = reference_stance(refs, robot::g1_model());
  std::printf("reference stance: feet tilted %.3f rad RMS (max %.3f), %.2f-%.2f m apart, travel %.2f m\n",
              stance.foot_tilt_rms_rad, stance.foot_tilt_max_rad, stance.stance_width_min_m, stance.stance_width_max_m,
              stance.foot_travel_max_m);
  EXPECT_GT(stance.foot_tilt_rms_rad, 0.15);
  EXPECT_GT(stance.stance_width_max_m, 0.6);
  EXPECT_LT(r.tracking.at("legs").rms, 0.30);
  EXPECT_LT(r.pelvis_height_rms_m, 0.035);
  EXPECT_EQ(r.commands_outside_limits, 0);
}

// Pushes of 80 N for 0.2 s at the pelvis from four directions while gesturing. Sideways the feet
// hold it; forward and back the capture point leaves the 0.17 m-long feet (without stepping the
// tracker holds 50 N, 60 N backwards topples it) and one recovery step catches it.
struct Push {
  int direction;  // 0: forward, 1: left, 2: back, 3: right
  double newtons;
  long steps;     // recovery steps expected
};
class PushWhileGesturing : public ::testing::TestWithParam<Push> {};

TEST_P(PushWhileGesturing, DoesNotFall) {
  const JointGains gains = g1_gains(robot::g1_model());
  const double angle = GetParam().direction * M_PI / 2;
  RunOptions o;
  o.inject.push_at_s = 3.0;
  o.inject.push_body = "pelvis";
  o.inject.push_force = GetParam().newtons * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
  o.inject.push_duration_s = 0.2;
  sim::Simulator sim(sim::SimOptions::realistic());
  TsidController tsid(sim.robot(), gains);
  const RunResult r = run_closed_loop(sim, tsid, gains, with_root(testing::arm_motion(gains, 6.0)), o);
  const long steps = tsid.diagnostics().steps;
  print(("push " + std::to_string(GetParam().newtons) + " N, direction " + std::to_string(GetParam().direction)).c_str(), r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_EQ(steps, GetParam().steps);
}
INSTANTIATE_TEST_SUITE_P(FourDirections, PushWhileGesturing,
                         ::testing::Values(Push{0, 80, 1}, Push{1, 80, 0}, Push{2, 80, 1}, Push{3, 80, 0}));

struct ModelError {
  const char* name;
  double friction_scale, mass_scale, mass_spread, latency_s;
};

class ModelErrors : public ::testing::TestWithParam<ModelError> {};

TEST_P(ModelErrors, GesturingDoesNotFall) {
  const ModelError& e = GetParam();
  sim::SimOptions so = sim::SimOptions::realistic(e.latency_s, 7);
  so.realism.friction_scale = e.friction_scale;
  so.realism.mass_scale = e.mass_scale;
  so.realism.mass_spread = e.mass_spread;
  const JointGains gains = g1_gains(robot::g1_model());
  sim::Simulator sim(so);
  TsidController tsid(sim.robot(), gains);
  const RunResult r = run_closed_loop(sim, tsid, gains, with_root(testing::arm_motion(gains, 6.0)), RunOptions{});
  print(e.name, r);
  EXPECT_EQ(tsid.diagnostics().steps, 0);  // gesturing alone never needs a step
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_LT(r.tracking.at("arms").rms, 0.08);
}
INSTANTIATE_TEST_SUITE_P(
    Realism, ModelErrors,
    ::testing::Values(ModelError{"friction_0_5x", 0.5, 1.0, 0.0, 0.002}, ModelError{"friction_1_5x", 1.5, 1.0, 0.0, 0.002},
                      ModelError{"masses_plus_10pct", 1.0, 1.1, 0.0, 0.002},
                      ModelError{"masses_minus_10pct", 1.0, 0.9, 0.0, 0.002},
                      ModelError{"masses_random_10pct", 1.0, 1.0, 0.1, 0.002},
                      ModelError{"latency_0ms", 1.0, 1.0, 0.0, 0.0}, ModelError{"latency_4ms", 1.0, 1.0, 0.0, 0.004},
                      ModelError{"all_at_once", 0.5, 1.1, 0.1, 0.004}),
    [](const ::testing::TestParamInfo<ModelError>& info) { return std::string(info.param.name); });

// A knee bend with the torso upright keeps the CoM over the feet: it is executed. A bow (pelvis
// pitched 0.5 rad, the waist another 0.5) would carry the CoM past the toes: the CoM is held over
// the feet instead (the reference is modified) and the robot stays up.
ReferenceMotion squat(double seconds, double depth, double pitch, double waist_pitch = 0.0) {
  const JointGains gains = g1_gains(robot::g1_model());
  const int T = static_cast<int>(seconds * 50);
  ReferenceMotion m = testing::arm_motion(gains, seconds, 0.0);
  for (int t = 0; t < T; ++t) {
    const double s = 0.5 - 0.5 * std::cos(2 * M_PI * t / T);
    for (int side = 0; side < 2; ++side) {
      const int base = 6 * side;
      m.dof_pos(t, base + 0) = gains.default_q[base + 0] - depth * s - pitch * s;  // hip pitch
      m.dof_pos(t, base + 3) = gains.default_q[base + 3] + 2 * depth * s;          // knee
      m.dof_pos(t, base + 4) = gains.default_q[base + 4] - depth * s;              // ankle pitch
    }
    m.dof_pos(t, 14) = waist_pitch * s;
  }
  m.dof_vel.setZero();
  for (int t = 1; t + 1 < T; ++t) m.dof_vel.row(t) = (m.dof_pos.row(t + 1) - m.dof_pos.row(t - 1)) * 25.0;
  for (int t = 0; t < T; ++t) {  // the pelvis pitched by the extra hip flexion
    const double s = 0.5 - 0.5 * std::cos(2 * M_PI * t / T);
    const double a = pitch * s;
    m.root_rot.row(t) << std::cos(a / 2), 0, std::sin(a / 2), 0;
  }
  return with_root(m);
}

TEST(ReferenceStance, TheStandingPoseIsFlatFootedAndStill) {
  const JointGains gains = g1_gains(robot::g1_model());
  const ReferenceStance st = reference_stance(with_root(testing::arm_motion(gains, 2.0)), robot::g1_model());
  EXPECT_LT(st.foot_tilt_max_rad, 0.01);
  EXPECT_NEAR(st.stance_width_min_m, 0.237, 0.005);
  EXPECT_NEAR(st.stance_width_max_m, st.stance_width_min_m, 1e-9);
  EXPECT_LT(st.foot_travel_max_m, 1e-9);
  EXPECT_EQ(st.foot_moving_share, 0.0);
}

TEST(WholeBody, ExecutesAKneeBendThatKeepsTheComOverTheFeet) {
  const RunResult r = run_realistic(squat(4.0, 0.3, 0.0), sim::SimOptions::realistic());
  print("knee bend", r);
  EXPECT_FALSE(r.fell);
  EXPECT_LT(r.tracking.at("legs").rms, 0.05);
  EXPECT_LT(r.pelvis_height_rms_m, 0.02);
}

TEST(WholeBody, HoldsTheComOverTheFeetWhenTheReferenceWouldNot) {
  sim::Simulator sim(sim::SimOptions::realistic());
  const JointGains gains = g1_gains(sim.robot());
  TsidController tsid(sim.robot(), gains);
  double clamp = 0;
  RunOptions o;
  o.on_frame = [&] { clamp = std::max(clamp, tsid.diagnostics().com_clamp_m); };
  o.frame_hz = 50;
  const RunResult r = run_closed_loop(sim, tsid, gains, squat(4.0, 0.1, 0.5, 0.5), o);
  print("bend forward past the toes", r);
  EXPECT_FALSE(r.fell);
  EXPECT_EQ(r.fault, Fault::kNone) << r.fault_detail;
  EXPECT_GT(clamp, 0.005);  // the reference CoM left the inner support (measured 1.2 cm) and was held back
  EXPECT_EQ(tsid.diagnostics().qp_failures, 0);
}

}  // namespace
}  // namespace sh::control
