// Gains (robot-side.md 3.2), reference files and the reference queue.
#include <gtest/gtest.h>

#include <cmath>

#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/core/error.h"
#include "sh/io/npy.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::control {
namespace {

TEST(Gains, MatchSonicsMotorClasses) {
  const JointGains g = g1_gains(robot::g1_model());
  // hip pitch (7520-22), hip yaw (7520-14), ankle pitch (2 x 5020), shoulder (5020), wrist pitch (4010)
  EXPECT_NEAR(g.kp[0], 99.098, 1e-3);
  EXPECT_NEAR(g.kd[0], 6.309, 1e-3);
  EXPECT_NEAR(g.kp[2], 40.179, 1e-3);
  EXPECT_NEAR(g.kd[2], 2.558, 1e-3);
  EXPECT_NEAR(g.kp[4], 28.501, 1e-3);
  EXPECT_NEAR(g.kd[4], 1.814, 1e-3);
  EXPECT_NEAR(g.kp[15], 14.251, 1e-3);
  EXPECT_NEAR(g.kd[15], 0.907, 1e-3);
  EXPECT_NEAR(g.kp[20], 16.778, 1e-3);
  EXPECT_NEAR(g.kd[20], 1.068, 1e-3);
  EXPECT_NEAR(g.action_scale[0], 0.35066, 1e-4);
  EXPECT_NEAR(g.action_scale[12], 0.54755, 1e-4);
  EXPECT_NEAR(g.action_scale[4], 0.43858, 1e-4);  // double 5020: single-motor scale
  EXPECT_NEAR(g.action_scale[15], 0.43858, 1e-4);
  EXPECT_NEAR(g.action_scale[27], 0.07450, 1e-4);
  EXPECT_DOUBLE_EQ(g.default_q[3], 0.669);
  EXPECT_DOUBLE_EQ(g.default_q[23], -0.2);
  EXPECT_EQ(g.group[12], JointGroup::kWaist);
  EXPECT_EQ(g.group[28], JointGroup::kArms);
  EXPECT_EQ(g.group[11], JointGroup::kLegs);
}

TEST(Gains, ActionModelRoundTrips) {
  const JointGains g = g1_gains(robot::g1_model());
  const Eigen::VectorXd a = Eigen::VectorXd::LinSpaced(29, -1, 1);
  const robot::MotorCommand c = action_to_command(g, a);
  EXPECT_LT((c.q - (g.default_q + g.action_scale.cwiseProduct(a))).norm(), 1e-12);
  EXPECT_EQ(c.dq.norm(), 0.0);
  EXPECT_EQ(c.tau.norm(), 0.0);
  EXPECT_LT((command_to_action(g, c.q) - a).norm(), 1e-12);
  EXPECT_THROW(action_to_command(g, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(ReferenceFile, ReadsReordersAndResamples) {
  const robot::RobotModel& model = robot::g1_model();
  const JointGains g = g1_gains(model);
  const ReferenceMotion m = testing::arm_motion(g, 2.0, 0.4, 30.0);
  std::vector<int> perm(29);
  for (int j = 0; j < 29; ++j) perm[j] = 28 - j;  // columns in reversed joint order
  const auto dir = sh::testing::temp_dir("control_ref");
  testing::write_reference(dir / "r.npz", m, model, perm);
  const ReferenceMotion r30 = read_reference_npz(dir / "r.npz", model, 30.0);
  ASSERT_EQ(r30.frames(), m.frames());
  EXPECT_LT((r30.dof_pos - m.dof_pos).cwiseAbs().maxCoeff(), 1e-12);  // back in hardware order
  const ReferenceMotion r50 = read_reference_npz(dir / "r.npz", model, 50.0);
  EXPECT_EQ(r50.fps, 50.0);
  EXPECT_EQ(r50.frames(), static_cast<int>(std::floor((m.frames() - 1) / 30.0 * 50.0)) + 1);
  // Frame k of the 50 Hz version at k / 50 s: compare with the 30 Hz sample at the same time.
  EXPECT_NEAR(r50.dof_pos(25, 15), m.dof_pos(15, 15), 1e-12);  // 0.5 s
  EXPECT_NEAR(r50.dof_vel(25, 15), m.dof_vel(15, 15), 0.05);
}

TEST(ReferenceFile, BadFilesAreNamedErrors) {
  const robot::RobotModel& model = robot::g1_model();
  const auto dir = sh::testing::temp_dir("control_ref_bad");
  EXPECT_THROW(read_reference_npz(dir / "missing.npz", model), sh::Error);
  io::NpzMembers z;
  z["fps"] = io::make_scalar(50, io::DType::kF8);
  z["dof_pos"] = io::make_array(motion::RowMatrixXd::Zero(10, 12), io::DType::kF8);
  io::write_npz(dir / "short.npz", z);
  try {
    read_reference_npz(dir / "short.npz", model);
    FAIL() << "accepted 12 joints";
  } catch (const sh::Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.npz"), std::string::npos);
  }
  motion::RowMatrixXd nan = motion::RowMatrixXd::Zero(10, 29);
  nan(3, 4) = std::nan("");
  z["dof_pos"] = io::make_array(nan, io::DType::kF8);
  io::write_npz(dir / "nan.npz", z);
  EXPECT_THROW(read_reference_npz(dir / "nan.npz", model), sh::Error);
  z.erase("fps");
  z["dof_pos"] = io::make_array(motion::RowMatrixXd::Zero(10, 29), io::DType::kF8);
  io::write_npz(dir / "nofps.npz", z);
  EXPECT_THROW(read_reference_npz(dir / "nofps.npz", model), sh::Error);
}

ReferenceMotion constant(double value, int frames) {
  ReferenceMotion m;
  m.dof_pos = motion::RowMatrixXd::Constant(frames, 29, value);
  m.dof_vel = motion::RowMatrixXd::Zero(frames, 29);
  m.root_pos = motion::RowMatrixXd::Zero(frames, 3);
  m.root_rot = motion::RowMatrixXd::Zero(frames, 4);
  m.root_rot.col(0).setOnes();
  return m;
}

TEST(ReferenceQueue, BlendsInFromTheStandingPoseAndOutAgain) {
  const Eigen::VectorXd def = Eigen::VectorXd::Zero(29);
  QueueOptions o;  // blend in / out 1 s = 50 ticks
  ReferenceQueue q(def, o);
  QueueOutput out = q.tick();
  EXPECT_EQ(out.mode, QueueMode::kIdle);
  EXPECT_EQ(out.window.size(), 10u);
  EXPECT_EQ(out.window[0].q.norm(), 0.0);
  q.push(constant(1.0, 200));
  double prev = 0;
  for (int k = 0; k < 50; ++k) {
    out = q.tick();
    EXPECT_EQ(out.mode, QueueMode::kEntering) << k;
    const double v = out.window[0].q[0];
    EXPECT_GE(v, prev - 1e-12);
    EXPECT_LT(v - prev, 0.04);  // smooth: at most 1.5 / 50 per tick
    prev = v;
  }
  EXPECT_NEAR(out.window[0].q[0], 1.0, 0.01);
  out = q.tick();
  EXPECT_EQ(out.mode, QueueMode::kTracking);
  EXPECT_DOUBLE_EQ(out.window[0].q[0], 1.0);
  // 200 frames, 51 played: the stream runs dry after 149 more, then the queue blends back.
  for (int k = 0; k < 149; ++k) out = q.tick();
  EXPECT_EQ(out.mode, QueueMode::kTracking);
  EXPECT_EQ(q.buffered(), 0);
  out = q.tick();
  EXPECT_EQ(out.mode, QueueMode::kLeaving);
  EXPECT_NEAR(out.window[0].q[0], 1.0, 1e-12);
  EXPECT_LT(out.window[9].q[0], 1.0);  // the window already shows the way down
  for (int k = 0; k < 50; ++k) out = q.tick();
  EXPECT_EQ(out.mode, QueueMode::kIdle);
  EXPECT_EQ(out.window[0].q.norm(), 0.0);
}

TEST(ReferenceQueue, WindowSlidesAndPadsWithTheLastFrame) {
  QueueOptions o;
  o.blend_in_s = 0;
  ReferenceQueue q(Eigen::VectorXd::Zero(29), o);
  ReferenceMotion m = constant(0, 5);
  for (int t = 0; t < 5; ++t) m.dof_pos.row(t).setConstant(t);
  q.push(m);
  QueueOutput out = q.tick();
  for (int k = 0; k < 10; ++k) EXPECT_DOUBLE_EQ(out.window[k].q[7], std::min(k, 4)) << k;
  out = q.tick();
  EXPECT_DOUBLE_EQ(out.window[0].q[7], 1.0);
  EXPECT_DOUBLE_EQ(out.window[9].q[7], 4.0);
  // Step 5 (SONIC's encoder): frames 0, 5, 10...
  QueueOptions s = o;
  s.window_step = 5;
  ReferenceQueue q5(Eigen::VectorXd::Zero(29), s);
  ReferenceMotion long_m = constant(0, 60);
  for (int t = 0; t < 60; ++t) long_m.dof_pos.row(t).setConstant(t);
  q5.push(long_m);
  out = q5.tick();
  EXPECT_DOUBLE_EQ(out.window[1].q[0], 5.0);
  EXPECT_DOUBLE_EQ(out.window[9].q[0], 45.0);
}

TEST(ReferenceQueue, JumpsToTheNewestChunkWhenTheBacklogGrows) {
  QueueOptions o;
  o.blend_in_s = 0;
  o.max_delay_s = 0.5;  // 25 frames
  ReferenceQueue q(Eigen::VectorXd::Zero(29), o);
  q.push(constant(1.0, 30));
  q.tick();
  q.push(constant(2.0, 20));  // 29 older frames in front of it: 0.58 s of delay
  const QueueOutput out = q.tick();
  EXPECT_TRUE(out.jumped);
  EXPECT_EQ(q.jumps(), 1);
  EXPECT_EQ(out.mode, QueueMode::kEntering);  // short blend from where it was
  EXPECT_NEAR(out.window[0].q[0], 1.0, 1e-12);
  QueueOutput later = out;
  for (int k = 0; k < 10; ++k) later = q.tick();
  EXPECT_DOUBLE_EQ(later.window[0].q[0], 2.0);
  // Below the limit: no jump.
  ReferenceQueue q2(Eigen::VectorXd::Zero(29), o);
  q2.push(constant(1.0, 10));
  q2.push(constant(2.0, 10));
  EXPECT_FALSE(q2.tick().jumped);
  // One long chunk is not a delay, however long it is.
  ReferenceQueue q3(Eigen::VectorXd::Zero(29), o);
  q3.push(constant(1.0, 500));
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(q3.tick().jumped);
  EXPECT_EQ(q3.jumps(), 0);
}

}  // namespace
}  // namespace sh::control
