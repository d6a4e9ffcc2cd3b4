// The realistic bench (SimOptions::realistic): joint friction as unitree_mujoco sets it, only the
// official four contact spheres per foot touch the floor, IMU noise, a state that arrives late,
// mass and friction randomisation, and the URDF velocity limits on the official-MJCF path.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

#include "sh/robot/g1.h"
#include "sh/sim/simulator.h"
#include "sh/testing/testing.h"

namespace sh::sim {
namespace {

MotorCommand hold_default(const Simulator& sim) {
  MotorCommand c = MotorCommand::zero(sim.num_joints());
  c.q = robot::g1_default_pose(sim.robot());
  c.kp.setConstant(100);
  c.kd.setConstant(2);
  return c;
}

TEST(Realism, JointFrictionAsUnitreeMujocoSetsIt) {
  Simulator sim(SimOptions::realistic());
  const mjModel* m = sim.mj_model();
  for (const robot::Joint& j : sim.robot().joints) {
    const int id = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
    const bool wrist = j.name.find("wrist") != std::string::npos;
    EXPECT_DOUBLE_EQ(m->dof_frictionloss[m->jnt_dofadr[id]], wrist ? 0.1 : 0.2) << j.name;
  }
  Simulator ideal;
  for (int k = 0; k < ideal.mj_model()->nv; ++k) EXPECT_EQ(ideal.mj_model()->dof_frictionloss[k], 0.0);
  EXPECT_DOUBLE_EQ(sim.pd_period(), 0.002);  // 2 physics steps of 1 ms per command
}

TEST(Realism, OnlyTheFourOfficialSpheresPerFootTouchTheFloor) {
  Simulator sim(SimOptions::realistic());
  sim.reset(robot::g1_default_pose(sim.robot()));
  const MotorCommand c = hold_default(sim);
  for (int i = 0; i < 100; ++i) sim.step(c);
  const mjModel* m = sim.mj_model();
  const mjData* d = sim.mj_data();
  ASSERT_GT(d->ncon, 0);
  for (int k = 0; k < d->ncon; ++k) {
    const mjContact& con = d->contact[k];
    const int g = m->geom_bodyid[con.geom1] == 0 ? con.geom2 : con.geom1;
    EXPECT_EQ(m->geom_type[g], mjGEOM_SPHERE);
    EXPECT_NEAR(m->geom_size[3 * g], 0.005, 1e-12);
  }
  // The ideal bench's fitted foot box reaches 1.7 cm further back than the heel spheres.
  Simulator ideal;
  int boxes = 0;
  for (int g = 0; g < ideal.mj_model()->ngeom; ++g)
    boxes += ideal.mj_model()->geom_type[g] == mjGEOM_BOX && ideal.mj_model()->geom_contype[g] != 0;
  EXPECT_GT(boxes, 0);
}

TEST(Realism, TheStateArrivesLateAndNoisy) {
  SimOptions exact_o = SimOptions::realistic(0.0);
  exact_o.realism.gyro_noise = exact_o.realism.orientation_noise = exact_o.realism.acc_noise = 0;
  SimOptions late_o = exact_o;
  late_o.realism.latency_s = 0.004;
  Simulator exact(exact_o), late(late_o);
  exact.reset(robot::g1_default_pose(exact.robot()));
  late.reset(robot::g1_default_pose(late.robot()));
  MotorCommand c = hold_default(exact);
  c.q[18] += 0.5;  // the left elbow moves
  std::vector<LowState> history;
  for (int i = 0; i < 50; ++i) {
    exact.step(c);
    late.step(c);
    history.push_back(exact.state());
    const LowState s = late.state();
    EXPECT_DOUBLE_EQ(s.received, late.time());
    if (i >= 2) {  // 4 ms = two 2 ms periods old
      EXPECT_NEAR(s.q[18], history[i - 2].q[18], 1e-12) << i;
      EXPECT_NEAR(s.time, history[i - 2].time, 1e-12);
    }
  }
  EXPECT_GT(std::abs(history.back().q[18] - history[history.size() - 3].q[18]), 1e-4);  // it did move

  // Two readings of the same instant differ by the noise alone (sqrt(2) sigma per axis).
  Simulator noisy(SimOptions::realistic(0.0, 3));
  noisy.reset(robot::g1_default_pose(noisy.robot()));
  double gyro = 0, tilt = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    noisy.step(hold_default(noisy));
    const LowState a = noisy.state(), b = noisy.state();
    gyro += (a.imu_gyro - b.imu_gyro).squaredNorm() / 6;
    tilt += std::pow(2 * std::acos(std::min(1.0, std::abs(a.imu_quat.dot(b.imu_quat)))), 2) / 6;
  }
  EXPECT_NEAR(std::sqrt(gyro / n), 5e-3, 1e-3);  // white, 5e-3 rad/s per axis
  EXPECT_NEAR(std::sqrt(tilt / n), 2e-3, 5e-4);  // 2e-3 rad per axis
}

TEST(Realism, MassesAndFrictionAreRandomisedBySeed) {
  SimOptions o = SimOptions::realistic();
  o.realism.mass_scale = 1.1;
  o.realism.mass_spread = 0.05;
  o.realism.friction_scale = 0.5;
  o.realism.seed = 11;
  Simulator a(o), b(o), base;
  double ma = 0, mb = 0, m0 = 0;
  for (int k = 1; k < base.mj_model()->nbody; ++k) {
    ma += a.mj_model()->body_mass[k];
    mb += b.mj_model()->body_mass[k];
    m0 += base.mj_model()->body_mass[k];
  }
  EXPECT_DOUBLE_EQ(ma, mb);  // the same seed, the same robot
  EXPECT_NEAR(ma / m0, 1.1, 0.03);
  const int floor = mj_name2id(a.mj_model(), mjOBJ_GEOM, "sh_floor");
  EXPECT_NEAR(a.mj_model()->geom_friction[3 * floor], 0.5 * base.mj_model()->geom_friction[3 * floor], 1e-12);
  o.realism.seed = 12;
  Simulator c(o);
  double mc = 0;
  for (int k = 1; k < c.mj_model()->nbody; ++k) mc += c.mj_model()->body_mass[k];
  EXPECT_NE(ma, mc);
  o.realism.mass_spread = 1.5;
  EXPECT_THROW(Simulator bad(o), std::invalid_argument);
}

TEST(Realism, OfficialMjcfKeepsTheVelocityLimits) {
  SH_REQUIRE_SHARED(xml, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  SimOptions o = SimOptions::realistic();
  o.model = xml.string();
  Simulator sim(o);
  const robot::RobotModel& g1 = robot::g1_model();
  for (const robot::Joint& j : sim.robot().joints) {
    ASSERT_TRUE(std::isfinite(j.velocity_limit)) << j.name;
    EXPECT_DOUBLE_EQ(j.velocity_limit, g1.joints[g1.joint_index(j.name)].velocity_limit) << j.name;
  }
}

}  // namespace
}  // namespace sh::sim
