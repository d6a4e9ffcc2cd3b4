// The safety monitor on its own: each fault latches damping; guard() enforces the limits.
#include <gtest/gtest.h>

#include <cmath>

#include "sh/control/g1_gains.h"
#include "sh/control/safety.h"
#include "sh/robot/g1.h"

namespace sh::control {
namespace {

sim::LowState standing_state(double t) {
  const JointGains g = g1_gains(robot::g1_model());
  sim::LowState s;
  s.time = t;
  s.q = g.default_q;
  s.dq = Eigen::VectorXd::Zero(29);
  return s;
}

TEST(Safety, HealthyStateKeepsControl) {
  SafetyMonitor m(robot::g1_model());
  EXPECT_EQ(m.check_state(standing_state(1.0), 1.004), Fault::kNone);
  EXPECT_FALSE(m.damping());
}

TEST(Safety, StaleStateTrips) {
  SafetyMonitor m(robot::g1_model());
  EXPECT_EQ(m.check_state(standing_state(1.0), 1.0 + 0.011), Fault::kStaleState);
  EXPECT_TRUE(m.damping());
  EXPECT_DOUBLE_EQ(m.fault_time(), 1.011);
  // Latched: a fresh state does not clear it; the operator does.
  EXPECT_EQ(m.check_state(standing_state(2.0), 2.0), Fault::kStaleState);
  m.clear();
  EXPECT_FALSE(m.damping());
}

TEST(Safety, JointSpeedOverItsLimitTrips) {
  const robot::RobotModel& g1 = robot::g1_model();
  SafetyMonitor m(g1);
  sim::LowState s = standing_state(0);
  s.dq[18] = 0.9 * g1.joints[18].velocity_limit;
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.dq[18] = 1.1 * g1.joints[18].velocity_limit;
  EXPECT_EQ(m.check_state(s, 0), Fault::kJointSpeed);
  EXPECT_NE(m.detail().find("left_elbow_joint"), std::string::npos);
}

TEST(Safety, FallAndNonFiniteStateTrip) {
  SafetyMonitor m(robot::g1_model());
  sim::LowState s = standing_state(0);
  const double a = 0.8;  // rad about x
  s.imu_quat = Eigen::Vector4d(std::cos(a / 2), std::sin(a / 2), 0, 0);
  EXPECT_NEAR(tilt_from_quat(s.imu_quat), 0.8, 1e-12);
  EXPECT_EQ(m.check_state(s, 0), Fault::kFall);
  SafetyMonitor m2(robot::g1_model());
  sim::LowState n = standing_state(0);
  n.q[3] = std::nan("");
  EXPECT_EQ(m2.check_state(n, 0), Fault::kNonFiniteState);
}

TEST(Safety, NonFiniteReferencesAndTargetsTrip) {
  const JointGains g = g1_gains(robot::g1_model());
  SafetyMonitor m(robot::g1_model());
  QueueOutput refs;
  RefFrame f;
  f.q = g.default_q;
  f.dq = Eigen::VectorXd::Zero(29);
  refs.window.assign(10, f);
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNone);
  refs.window[7].dq[2] = INFINITY;
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNonFiniteReference);
  SafetyMonitor m2(robot::g1_model());
  sim::MotorCommand c = action_to_command(g, Eigen::VectorXd::Zero(29));
  EXPECT_EQ(m2.check_command(c, 0), Fault::kNone);
  c.q[10] = std::nan("");
  EXPECT_EQ(m2.check_command(c, 0), Fault::kNonFiniteTarget);
}

TEST(Safety, TargetsFarOutOfRangeTripAndGuardClampsEverything) {
  const robot::RobotModel& g1 = robot::g1_model();
  const JointGains g = g1_gains(g1);
  SafetyMonitor m(g1);
  sim::MotorCommand c = action_to_command(g, Eigen::VectorXd::Zero(29));
  c.q[5] = g1.joints[5].upper + 0.1;  // within the tolerance: clamped, no fault
  EXPECT_EQ(m.check_command(c, 0), Fault::kNone);
  EXPECT_FALSE(m.within_limits(c));
  EXPECT_GT(m.guard(&c), 0);
  EXPECT_TRUE(m.within_limits(c));
  EXPECT_DOUBLE_EQ(c.q[5], g1.joints[5].upper);
  c.q[18] = g1.joints[18].lower - 0.5;
  EXPECT_EQ(m.check_command(c, 0.02), Fault::kTargetOutOfRange);
  // Whatever comes in, guard() sends nothing outside the limits.
  sim::MotorCommand bad = c;
  bad.q.setConstant(std::nan(""));
  bad.kp.setConstant(-5);
  bad.kd.setConstant(INFINITY);
  m.guard(&bad);
  EXPECT_TRUE(m.within_limits(bad));
  EXPECT_GE(bad.kp.minCoeff(), 0.0);
  // Damping: no stiffness, kd 8, positions inside the range.
  sim::LowState s = standing_state(0);
  s.q[18] = 9.0;
  const sim::MotorCommand d = m.damping_command(s);
  EXPECT_EQ(d.kp.norm(), 0.0);
  EXPECT_DOUBLE_EQ(d.kd[0], 8.0);
  EXPECT_TRUE(m.within_limits(d));
}

}  // namespace
}  // namespace sh::control
