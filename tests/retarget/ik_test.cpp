// The IK solver: convergence on reachable targets, the joint-limit box, the stop rule, and the
// GMR quirks decided in the config (velocity limit, first frame, initial pose).
#include <random>

#include <gtest/gtest.h>

#include "sh/motion/rotation.h"
#include "sh/retarget/ik.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace {

using sh::retarget::IkSolver;
using sh::retarget::RobotPose;
using sh::retarget::TargetFrame;

const sh::robot::RobotModel& g1() { return sh::robot::g1_model(); }

// Targets = the matched bodies' poses at a configuration of the robot itself.
TargetFrame targets_of(const sh::retarget::RetargetConfig& c, const RobotPose& p) {
  sh::robot::RobotData d = sh::robot::make_data(g1());
  sh::robot::forward_kinematics(g1(), p.base_pos, p.base_quat, p.q, &d);
  TargetFrame t;
  for (const auto& m : c.match) {
    const int b = g1().body_index(m.robot_body);
    t.pos.push_back(d.xpos[b]);
    t.rot.push_back(d.xmat[b]);
  }
  return t;
}

RobotPose random_pose(const IkSolver& ik, unsigned seed, double spread) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  RobotPose p;
  p.base_pos = Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.75);
  p.base_quat = sh::motion::axis_angle_to_quat(Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.5 * u(rng)));
  p.q.resize(29);
  for (int j = 0; j < 29; ++j) {
    const double mid = 0.5 * (ik.lower()[j] + ik.upper()[j]), half = 0.5 * (ik.upper()[j] - ik.lower()[j]);
    p.q[j] = mid + spread * half * u(rng);
  }
  return p;
}

TEST(Ik, ConvergesOnReachableTargetsWhenWarmStarted) {
  const auto c = sh::retarget::load_config();
  IkSolver ik(g1(), c);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const RobotPose truth = random_pose(ik, seed, 0.4);
    const TargetFrame t = targets_of(c, truth);
    RobotPose p = truth;
    for (int j = 0; j < 29; ++j) p.q[j] += 0.05 * ((j % 3) - 1);
    sh::retarget::IkFrameStats st;
    for (int frame = 0; frame < 20; ++frame) ik.solve(t, &p, &st);  // a held pose, warm-started
    for (size_t i = 0; i < c.match.size(); ++i) {
      EXPECT_LT(st.pos_error[i], 2e-3) << c.match[i].robot_body << " seed " << seed;
      EXPECT_LT(st.rot_error[i], 2e-2) << c.match[i].robot_body << " seed " << seed;
    }
  }
}

TEST(Ik, NeverLeavesTheLimitsEvenForUnreachableTargets) {
  const auto c = sh::retarget::load_config();
  IkSolver ik(g1(), c);
  // Every limit is intersected with GMR's narrower IK ranges.
  const int elbow = g1().joint_index("left_elbow_joint");
  EXPECT_DOUBLE_EQ(ik.upper()[elbow], 1.7);
  EXPECT_DOUBLE_EQ(ik.lower()[elbow], g1().joints[elbow].lower);
  RobotPose truth = random_pose(ik, 9, 0.2);
  TargetFrame t = targets_of(c, truth);
  for (size_t i = 0; i < t.pos.size(); ++i) {
    t.pos[i] += Eigen::Vector3d(0.8 * std::sin(i), 0.8 * std::cos(i), 0.5);  // far off
    t.rot[i] = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(2.5 * std::cos(3.0 * i), 1.0, 0.2)) * t.rot[i];
  }
  RobotPose p = truth;
  sh::retarget::IkFrameStats st;
  int pinned = 0;
  for (int frame = 0; frame < 30; ++frame) {
    ik.solve(t, &p, &st);
    for (int j = 0; j < 29; ++j) {
      ASSERT_GE(p.q[j], ik.lower()[j]);
      ASSERT_LE(p.q[j], ik.upper()[j]);
    }
  }
  for (int j = 0; j < 29; ++j) pinned += std::min(p.q[j] - ik.lower()[j], ik.upper()[j] - p.q[j]) < 1e-3;
  EXPECT_GT(pinned, 0);  // the box did bind
}

TEST(Ik, StopRuleBoundsTheSolves) {
  auto c = sh::retarget::load_config();
  IkSolver ik(g1(), c);
  const RobotPose truth = random_pose(ik, 4, 0.5);
  const TargetFrame t = targets_of(c, truth);
  sh::retarget::IkFrameStats st;
  RobotPose p = ik.initial_pose(t);
  ik.solve(t, &p, &st);
  EXPECT_GE(st.solves, 2);
  EXPECT_LE(st.solves, 22);
  EXPECT_GT(st.solves, 2);  // far from the start the error keeps dropping by > 1e-3
  // Tolerance so large that no further solve is made: one per stage.
  auto c2 = sh::retarget::load_config({}, {"ik.stop_tolerance=1e9"});
  IkSolver ik2(g1(), c2);
  p = ik2.initial_pose(t);
  ik2.solve(t, &p, &st);
  EXPECT_EQ(st.solves, 2);
  auto c3 = sh::retarget::load_config({}, {"ik.stop_tolerance=0", "ik.max_extra_solves=4"});
  IkSolver ik3(g1(), c3);
  p = ik3.initial_pose(t);
  ik3.solve(t, &p, &st);
  EXPECT_EQ(st.solves, 10);
}

TEST(Ik, VelocityLimitQuirkIsOffByDefaultAndBoundsTheStepWhenOn) {
  auto c = sh::retarget::load_config({}, {"ik.max_extra_solves=0"});
  const RobotPose truth = random_pose(IkSolver(g1(), c), 5, 0.6);
  const TargetFrame t = targets_of(c, truth);
  sh::retarget::IkFrameStats st;
  IkSolver off(g1(), c);
  RobotPose p = off.initial_pose(t);
  const Eigen::VectorXd q0 = p.q;
  off.solve(t, &p, &st);
  EXPECT_GT((p.q - q0).cwiseAbs().maxCoeff(), 0.1);  // GMR as run: no velocity box
  auto cv = sh::retarget::load_config({}, {"ik.max_extra_solves=0", "ik.velocity_limit=9.42477796"});
  IkSolver on(g1(), cv);
  p = on.initial_pose(t);
  on.solve(t, &p, &st);
  ASSERT_EQ(st.solves, 2);
  EXPECT_LE((p.q - q0).cwiseAbs().maxCoeff(), 2 * 9.42477796 * 0.002 + 1e-12);
}

TEST(Ik, FirstFrameStartsFromTheNominalPose) {
  const auto c = sh::retarget::load_config();
  IkSolver ik(g1(), c);
  const RobotPose truth = random_pose(ik, 6, 0.3);
  const TargetFrame t = targets_of(c, truth);
  RobotPose p = ik.initial_pose(t);
  EXPECT_EQ(p.q, Eigen::VectorXd::Zero(29));
  EXPECT_LE((p.base_pos - t.pos[0]).norm(), 1e-15);  // "target": base at the pelvis target
  const auto cn = sh::retarget::load_config({}, {"ik.first_frame_base=nominal", "ik.initial_qpos=robot_initial_qpos"});
  IkSolver ikn(g1(), cn);
  p = ikn.initial_pose(t);
  EXPECT_LE((p.base_pos - Eigen::Vector3d(0, 0, 0.793)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(p.q[g1().joint_index("left_knee_joint")], 0.8);
  EXPECT_DOUBLE_EQ(p.q[g1().joint_index("right_shoulder_roll_joint")], -0.87);
}

}  // namespace
