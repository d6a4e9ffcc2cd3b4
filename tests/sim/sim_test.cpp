// The G1 in MuJoCo 2.2.2: the generated and the adapted official MJCF load, the state is what
// the robot reports (hardware order, IMU), the PD loop is stable with armature, torques are
// saturated, pushes and joint kicks act.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>

#include "sh/core/error.h"
#include "sh/robot/g1.h"
#include "sh/sim/mjcf.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"

namespace sh::sim {
namespace {

// The G1's standing pose (robot-side.md 3.2), hardware order.
Eigen::VectorXd standing() {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(29);
  const double leg[6] = {-0.312, 0, 0, 0.669, -0.363, 0};
  for (int i = 0; i < 6; ++i) q[i] = q[6 + i] = leg[i];
  const double larm[7] = {0.2, 0.2, 0, 0.6, 0, 0, 0}, rarm[7] = {0.2, -0.2, 0, 0.6, 0, 0, 0};
  for (int i = 0; i < 7; ++i) {
    q[15 + i] = larm[i];
    q[22 + i] = rarm[i];
  }
  return q;
}

MotorCommand hold(const Eigen::VectorXd& q, double kp, double kd) {
  MotorCommand c = MotorCommand::zero(29);
  c.q = q;
  c.kp.setConstant(kp);
  c.kd.setConstant(kd);
  return c;
}

TEST(Mjcf, BuiltInModelCompilesWithItsMassesAndArmature) {
  const robot::RobotModel& g1 = robot::g1_model();
  Simulator sim;
  const mjModel* m = sim.mj_model();
  EXPECT_EQ(m->nq, 36);
  EXPECT_EQ(m->nv, 35);
  EXPECT_EQ(m->nu, 0);  // torques are applied by the PD loop, not by MuJoCo actuators
  double mass = 0;
  for (int b = 1; b < m->nbody; ++b) mass += m->body_mass[b];
  EXPECT_NEAR(mass, g1.total_mass(), 1e-6);
  for (int j = 0; j < 29; ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, g1.joints[j].name.c_str());
    ASSERT_GE(id, 0) << g1.joints[j].name;
    EXPECT_NEAR(m->dof_armature[m->jnt_dofadr[id]], g1.joints[j].armature, 1e-12);
    EXPECT_GT(m->dof_armature[m->jnt_dofadr[id]], 0.0);
    EXPECT_NEAR(m->jnt_range[2 * id], g1.joints[j].lower, 1e-9);
    EXPECT_NEAR(m->jnt_range[2 * id + 1], g1.joints[j].upper, 1e-9);
  }
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "sh_floor"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_SITE, "imu_in_pelvis"), 0);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
}

TEST(Mjcf, GeneratedTextIsSelfContained) {
  const std::string xml = mjcf_from_model(robot::g1_model());
  EXPECT_NE(xml.find("autolimits=\"true\""), std::string::npos);
  EXPECT_NE(xml.find("<freejoint"), std::string::npos);
  EXPECT_EQ(xml.find("actuatorfrcrange"), std::string::npos);
  EXPECT_EQ(xml.find("mesh"), std::string::npos);  // primitives only: no files needed
}

TEST(Simulator, StateIsInHardwareOrderWithAnUprightImu) {
  Simulator sim;
  const Eigen::VectorXd q0 = standing();
  sim.reset(q0);
  const LowState s = sim.state();
  ASSERT_EQ(s.q.size(), 29);
  EXPECT_LT((s.q - q0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(s.dq.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(s.imu_quat[0], 1.0, 1e-12);
  EXPECT_EQ(s.tick, 0u);
  // Feet on the floor: the pelvis stands at the G1's height for this pose.
  const Truth t = sim.truth();
  EXPECT_GT(t.base_pos.z(), 0.70);
  EXPECT_LT(t.base_pos.z(), 0.80);
}

TEST(Simulator, CommandsReachTheNamedJoint) {
  // Command only the right elbow somewhere else: it alone moves (per hardware index).
  Simulator sim;
  const Eigen::VectorXd q0 = standing();
  sim.reset(q0);
  const int elbow = sim.robot().joint_index("right_elbow_joint");
  ASSERT_EQ(elbow, 25);
  Eigen::VectorXd target = q0;
  target[elbow] = 1.2;
  for (int k = 0; k < 250; ++k) sim.step(hold(target, 40, 2));  // 0.5 s
  const LowState s = sim.state();
  EXPECT_NEAR(s.q[elbow], 1.2, 0.15);
  EXPECT_NEAR(s.q[18], q0[18], 0.1);  // the left elbow did not follow
  EXPECT_EQ(s.tick, 500u);            // ms
  EXPECT_NEAR(s.time, 0.5, 1e-9);
}

TEST(Simulator, PdLoopIsStableWithArmatureAndTorquesSaturate) {
  Simulator sim;
  sim.reset(standing());
  // Stiff gains everywhere (the ankles and wrists are the light links that diverge without
  // armature) for 1 s: finite, no MuJoCo warnings.
  for (int k = 0; k < 500; ++k) sim.step(hold(standing(), 100, 3));
  const LowState s = sim.state();
  EXPECT_TRUE(s.q.allFinite());
  EXPECT_TRUE(s.dq.allFinite());
  EXPECT_EQ(sim.mujoco_warnings(), 0);
  // A far target with a huge gain: every torque stays within its motor's effort limit.
  Eigen::VectorXd far = standing();
  far[3] += 1.0;
  far[18] += 1.0;
  sim.step(hold(far, 5000, 0));
  const Truth t = sim.truth();
  for (int j = 0; j < 29; ++j) EXPECT_LE(std::abs(t.tau[j]), sim.robot().joints[j].effort_limit + 1e-9) << j;
  EXPECT_NEAR(std::abs(t.tau[3]), sim.robot().joints[3].effort_limit, 1e-9);  // saturated
}

TEST(Simulator, NonFiniteCommandsNeverReachMuJoCo) {
  Simulator sim;
  sim.reset(standing());
  MotorCommand c = hold(standing(), 50, 2);
  c.q[4] = std::nan("");
  sim.step(c);
  EXPECT_EQ(sim.nonfinite_commands(), 1);
  EXPECT_TRUE(sim.state().q.allFinite());
  EXPECT_THROW(sim.step(MotorCommand::zero(28)), std::invalid_argument);
}

TEST(Simulator, GyroIsThePelvisAngularVelocityInTheImuFrame) {
  Simulator sim;
  sim.reset(standing());
  mjData* d = sim.mj_data();
  d->qvel[3] = 0.3;
  d->qvel[4] = -0.2;
  d->qvel[5] = 0.1;
  const LowState s = sim.state();
  EXPECT_NEAR(s.imu_gyro.x(), 0.3, 1e-12);
  EXPECT_NEAR(s.imu_gyro.y(), -0.2, 1e-12);
  EXPECT_NEAR(s.imu_gyro.z(), 0.1, 1e-12);
}

TEST(Simulator, PushMovesTheRobotAndKickSetsAJointSpeed) {
  Simulator sim;
  sim.reset(standing());
  sim.push("torso_link", Eigen::Vector3d(0, 400, 0), 0.2);
  for (int k = 0; k < 100; ++k) sim.step(hold(standing(), 80, 3));
  EXPECT_GT(sim.truth().base_pos.y(), 0.02);
  sim.kick_joint(18, 25.0);
  EXPECT_DOUBLE_EQ(sim.state().dq[18], 25.0);
  EXPECT_THROW(sim.push("no_such_body", Eigen::Vector3d::Zero(), 1), std::invalid_argument);
}

TEST(Simulator, RejectsBadOptions) {
  SimOptions o;
  o.model = "/nonexistent/g1.xml";
  EXPECT_THROW(Simulator{o}, sh::Error);
  SimOptions t;
  t.mjcf.timestep = 0.5;
  EXPECT_THROW(Simulator{t}, std::invalid_argument);
}

TEST(Simulator, OfficialMjcfAdaptedAtLoadTime) {
  SH_REQUIRE_SHARED(xml, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  SimOptions o;
  o.model = xml.string();
  Simulator sim(o);
  const mjModel* m = sim.mj_model();
  EXPECT_EQ(m->nq, 36);
  EXPECT_EQ(sim.num_joints(), 29);
  for (int j = 0; j < 29; ++j) EXPECT_EQ(sim.robot().joints[j].name, robot::kG1JointNames[j]);
  // Armature was added (the file has none) and the robot stands on the added floor.
  const int knee = mj_name2id(m, mjOBJ_JOINT, "left_knee_joint");
  EXPECT_NEAR(m->dof_armature[m->jnt_dofadr[knee]], robot::g1_model().joints[3].armature, 1e-12);
  sim.reset(standing());
  for (int k = 0; k < 100; ++k) sim.step(hold(standing(), 100, 3));
  const Truth t = sim.truth();
  EXPECT_GT(t.contacts, 0);
  EXPECT_GT(t.base_pos.z(), 0.65);
  EXPECT_TRUE(sim.state().q.allFinite());
}

}  // namespace
}  // namespace sh::sim
