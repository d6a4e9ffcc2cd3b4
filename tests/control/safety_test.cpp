// The safety monitor on its own: each fault latches damping; guard() enforces the limits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "sh/control/g1_gains.h"
#include "sh/control/safety.h"
#include "sh/robot/g1.h"

namespace sh::control {
namespace {

// A healthy standing state sampled and received at t (the simulator's convention); no motor
// status vectors (the simulator reports none).
robot::LowState standing_state(double t) {
  const JointGains g = g1_gains(robot::g1_model());
  robot::LowState s;
  s.time = t;
  s.received = t;
  s.q = g.default_q;
  s.dq = Eigen::VectorXd::Zero(29);
  return s;
}

QueueOutput standing_refs(int frames = 10) {
  const JointGains g = g1_gains(robot::g1_model());
  RefFrame f;
  f.q = g.default_q;
  f.dq = Eigen::VectorXd::Zero(29);
  QueueOutput refs;
  refs.window.assign(frames, f);
  return refs;
}

robot::MotorCommand standing_command() {
  return action_to_command(g1_gains(robot::g1_model()), Eigen::VectorXd::Zero(29));
}

int joint(const std::string& name) {
  const int j = robot::g1_model().joint_index(name);
  EXPECT_GE(j, 0) << name;
  return j;
}

constexpr double kSonicShoulderKp = 14.25;  // SONIC's 5020 gain (armature * (2 pi 10 Hz)^2)

TEST(Safety, HealthyStateKeepsControl) {
  SafetyMonitor m(robot::g1_model());
  EXPECT_EQ(m.check_state(standing_state(1.0), 1.004), Fault::kNone);
  EXPECT_EQ(m.check_reference(standing_refs(), 1.004), Fault::kNone);
  EXPECT_EQ(m.check_command(standing_command(), 1.004), Fault::kNone);
  EXPECT_EQ(m.check_command_age(1.0, 1.004), Fault::kNone);
  EXPECT_FALSE(m.damping());
  EXPECT_TRUE(m.within_limits(standing_command()));
}

TEST(Safety, StaleStateTrips) {
  SafetyMonitor m(robot::g1_model(), simulation_safety());
  EXPECT_EQ(m.check_state(standing_state(1.0), 1.0 + 0.011), Fault::kStaleState);
  EXPECT_TRUE(m.damping());
  EXPECT_DOUBLE_EQ(m.fault_time(), 1.011);
  // Latched: a fresh state does not clear it; the operator does.
  EXPECT_EQ(m.check_state(standing_state(2.0), 2.0), Fault::kStaleState);
  m.clear();
  EXPECT_FALSE(m.damping());
}

TEST(Safety, StaleStateThresholdsForHardwareAndSimulation) {
  // The hardware default: 100 ms of host receive time; the robot's own clock is not used.
  robot::LowState s = standing_state(1.0);
  s.time = 12345.0;  // robot clock, unrelated to the host's
  {
    SafetyMonitor m(robot::g1_model());
    EXPECT_DOUBLE_EQ(m.options().max_state_age_s, 0.1);
    EXPECT_EQ(m.check_state(s, 1.09), Fault::kNone) << m.detail();
    EXPECT_EQ(m.check_state(s, 1.11), Fault::kStaleState);
    EXPECT_NE(m.detail().find("0.11"), std::string::npos) << m.detail();
  }
  {
    SafetyMonitor m(robot::g1_model(), hardware_safety());
    EXPECT_EQ(m.check_state(s, 1.09), Fault::kNone);
  }
  // The simulator keeps 10 ms.
  {
    SafetyMonitor m(robot::g1_model(), simulation_safety());
    EXPECT_DOUBLE_EQ(m.options().max_state_age_s, 0.01);
    EXPECT_EQ(m.check_state(s, 1.009), Fault::kNone);
    EXPECT_EQ(m.check_state(s, 1.011), Fault::kStaleState);
  }
}

TEST(Safety, CommandWatchdogTripsAfterThreeControlPeriods) {
  SafetyMonitor m(robot::g1_model());
  EXPECT_DOUBLE_EQ(m.options().max_command_age_s, 0.06);
  EXPECT_EQ(m.check_command_age(1.0, 1.02), Fault::kNone);
  EXPECT_EQ(m.check_command_age(1.0, 1.059), Fault::kNone);
  EXPECT_EQ(m.check_command_age(1.0, 1.061), Fault::kStaleCommand);
  EXPECT_TRUE(m.damping());
  EXPECT_DOUBLE_EQ(m.fault_time(), 1.061);
  EXPECT_STREQ(fault_name(m.fault()), "stale_command");
  EXPECT_EQ(m.check_command_age(1.06, 1.07), Fault::kStaleCommand);  // latched
  SafetyMonitor never(robot::g1_model());
  EXPECT_EQ(never.check_command_age(std::nan(""), 1.0), Fault::kStaleCommand);
}

TEST(Safety, EstopLatchesAndNamesItsSource) {
  SafetyMonitor m(robot::g1_model());
  m.estop(3.5, "gamepad select");
  EXPECT_TRUE(m.damping());
  EXPECT_EQ(m.fault(), Fault::kEstop);
  EXPECT_DOUBLE_EQ(m.fault_time(), 3.5);
  EXPECT_NE(m.detail().find("gamepad select"), std::string::npos) << m.detail();
  EXPECT_STREQ(fault_name(Fault::kEstop), "estop");
  // A healthy state and command do not release it.
  EXPECT_EQ(m.check_state(standing_state(3.6), 3.6), Fault::kEstop);
  EXPECT_EQ(m.check_command(standing_command(), 3.6), Fault::kEstop);
  m.clear();
  EXPECT_FALSE(m.damping());
  // An e-stop after another fault keeps the first fault as the cause.
  m.check_command_age(0.0, 1.0);
  m.estop(1.1, "keyboard");
  EXPECT_EQ(m.fault(), Fault::kStaleCommand);
}

TEST(Safety, JointSpeedOverItsLimitTrips) {
  const robot::RobotModel& g1 = robot::g1_model();
  SafetyMonitor m(g1);
  robot::LowState s = standing_state(0);
  s.dq[18] = 0.9 * g1.joints[18].velocity_limit;
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.dq[18] = 1.1 * g1.joints[18].velocity_limit;
  EXPECT_EQ(m.check_state(s, 0), Fault::kJointSpeed);
  EXPECT_NE(m.detail().find("left_elbow_joint"), std::string::npos);
}

TEST(Safety, UnknownVelocityLimitFallsBackTo40) {
  robot::RobotModel model = robot::g1_model();
  for (robot::Joint& j : model.joints) j.velocity_limit = std::numeric_limits<double>::infinity();
  SafetyMonitor m(model);
  EXPECT_DOUBLE_EQ(m.velocity_limits()[18], 40.0);
  robot::LowState s = standing_state(0);
  s.dq[18] = 39.0;
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.dq[18] = 41.0;
  EXPECT_EQ(m.check_state(s, 0), Fault::kJointSpeed);
}

TEST(Safety, FallAndNonFiniteStateTrip) {
  SafetyMonitor m(robot::g1_model());
  robot::LowState s = standing_state(0);
  const double a = 0.8;  // rad about x
  s.imu_quat = Eigen::Vector4d(std::cos(a / 2), std::sin(a / 2), 0, 0);
  EXPECT_NEAR(tilt_from_quat(s.imu_quat), 0.8, 1e-12);
  EXPECT_EQ(m.check_state(s, 0), Fault::kFall);
  SafetyMonitor m2(robot::g1_model());
  robot::LowState n = standing_state(0);
  n.q[3] = std::nan("");
  EXPECT_EQ(m2.check_state(n, 0), Fault::kNonFiniteState);
}

TEST(Safety, MotorErrorTripsNamingJointAndCode) {
  const int lsr = joint("left_shoulder_roll_joint");
  SafetyMonitor m(robot::g1_model());
  robot::LowState s = standing_state(0);
  s.motor_error = Eigen::VectorXi::Zero(29);
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.motor_error[lsr] = 0x400;
  EXPECT_EQ(m.check_state(s, 0.002), Fault::kMotorError);
  EXPECT_NE(m.detail().find("left_shoulder_roll_joint"), std::string::npos) << m.detail();
  EXPECT_NE(m.detail().find("0x00000400"), std::string::npos) << m.detail();
  EXPECT_STREQ(fault_name(Fault::kMotorError), "motor_error");
}

TEST(Safety, OverTemperatureTripsNamingJoint) {
  const int knee = joint("right_knee_joint");
  SafetyMonitor m(robot::g1_model());
  EXPECT_DOUBLE_EQ(m.options().max_temperature_c, 90.0);
  robot::LowState s = standing_state(0);
  s.temperature = Eigen::VectorXd::Constant(29, 45.0);
  s.temperature[knee] = 89.9;
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.temperature[knee] = 90.0;  // at the limit: trips
  EXPECT_EQ(m.check_state(s, 0), Fault::kOverTemperature);
  EXPECT_NE(m.detail().find("right_knee_joint"), std::string::npos) << m.detail();
  EXPECT_STREQ(fault_name(Fault::kOverTemperature), "over_temperature");
  // A NaN temperature is a broken sensor reading, not a cool motor.
  SafetyMonitor m2(robot::g1_model());
  s.temperature[knee] = std::nan("");
  EXPECT_EQ(m2.check_state(s, 0), Fault::kNonFiniteState);
}

TEST(Safety, MotorStatusVectorsOfTheWrongLengthTrip) {
  SafetyMonitor m(robot::g1_model());
  robot::LowState s = standing_state(0);
  s.temperature = Eigen::VectorXd::Constant(12, 40.0);
  EXPECT_EQ(m.check_state(s, 0), Fault::kSizeMismatch);
  SafetyMonitor m2(robot::g1_model());
  robot::LowState t = standing_state(0);
  t.q.conservativeResize(28);
  EXPECT_EQ(m2.check_state(t, 0), Fault::kSizeMismatch);
}

TEST(Safety, ModeMachineMismatchTrips) {
  robot::LowState s = standing_state(0);
  s.mode_machine = 6;
  SafetyMonitor unchecked(robot::g1_model());  // default 0: not checked
  EXPECT_EQ(unchecked.check_state(s, 0), Fault::kNone);
  SafetyOptions o;
  o.expected_mode_machine = 5;  // g1_29dof_rev_1_0
  SafetyMonitor m(robot::g1_model(), o);
  s.mode_machine = 5;
  EXPECT_EQ(m.check_state(s, 0), Fault::kNone);
  s.mode_machine = 6;
  EXPECT_EQ(m.check_state(s, 0), Fault::kModeMachine);
  EXPECT_NE(m.detail().find("6"), std::string::npos) << m.detail();
  EXPECT_NE(m.detail().find("5"), std::string::npos) << m.detail();
  EXPECT_STREQ(fault_name(Fault::kModeMachine), "mode_machine");
}

TEST(Safety, NonFiniteReferencesAndTargetsTrip) {
  SafetyMonitor m(robot::g1_model());
  QueueOutput refs = standing_refs();
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNone);
  refs.window[7].dq[2] = INFINITY;
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNonFiniteReference);
  SafetyMonitor m2(robot::g1_model());
  robot::MotorCommand c = standing_command();
  EXPECT_EQ(m2.check_command(c, 0), Fault::kNone);
  c.q[10] = std::nan("");
  EXPECT_EQ(m2.check_command(c, 0), Fault::kNonFiniteTarget);
}

// Finding 3 of the robot review: an arm abducted to the shoulder-roll limit needs ~4 N m against
// gravity; with kp 14.25 the controller's target is the reference + 0.28 rad.
TEST(Safety, GravityFeedForwardAtShoulderRollLimitDoesNotTrip) {
  const robot::RobotModel& g1 = robot::g1_model();
  const int lsr = joint("left_shoulder_roll_joint"), rsr = joint("right_shoulder_roll_joint");
  ASSERT_DOUBLE_EQ(g1.joints[lsr].upper, 2.2515);
  ASSERT_DOUBLE_EQ(g1.joints[rsr].lower, -2.2515);
  EXPECT_NEAR(g1_gains(g1).kp[lsr], kSonicShoulderKp, 0.01);
  SafetyMonitor m(g1);
  QueueOutput refs = standing_refs();
  for (RefFrame& f : refs.window) {
    f.q[lsr] = 2.2515;
    f.q[rsr] = -2.2515;
  }
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNone) << m.detail();
  robot::MotorCommand c = standing_command();
  c.kp[lsr] = c.kp[rsr] = kSonicShoulderKp;
  c.q[lsr] = 2.53;  // 2.2515 + 3.99 N m / 14.25
  c.q[rsr] = -2.53;
  EXPECT_EQ(m.check_command(c, 0), Fault::kNone) << m.detail();
  EXPECT_FALSE(m.damping());
  // Even at full speed along the limit (kd * dq_ref feed-forward on top), still within the
  // feed-forward bound of 25 N m / 14.25 = 1.75 rad.
  c.q[lsr] = 2.2515 + 0.28 + 0.064 * 10;
  EXPECT_EQ(m.check_command(c, 0), Fault::kNone) << m.detail();
}

TEST(Safety, ReferenceOutsideTheRangeTrips) {
  const robot::RobotModel& g1 = robot::g1_model();
  const int lsr = joint("left_shoulder_roll_joint");
  SafetyMonitor m(g1);
  QueueOutput refs = standing_refs();
  refs.window[4].q[lsr] = g1.joints[lsr].upper + 0.1;  // within the 0.2 rad tolerance
  EXPECT_EQ(m.check_reference(refs, 0), Fault::kNone);
  refs.window[4].q[lsr] = g1.joints[lsr].upper + 0.3;  // a future frame: the whole window counts
  EXPECT_EQ(m.check_reference(refs, 0.02), Fault::kReferenceOutOfRange);
  EXPECT_NE(m.detail().find("left_shoulder_roll_joint"), std::string::npos) << m.detail();
  EXPECT_NE(m.detail().find("frame 4"), std::string::npos) << m.detail();
  EXPECT_STREQ(fault_name(Fault::kReferenceOutOfRange), "reference_out_of_range");
  SafetyMonitor below(g1);
  QueueOutput low = standing_refs();
  low.window[0].q[lsr] = g1.joints[lsr].lower - 0.3;
  EXPECT_EQ(below.check_reference(low, 0), Fault::kReferenceOutOfRange);
}

TEST(Safety, TargetBeyondRangeToleranceAndFeedForwardBoundTrips) {
  const robot::RobotModel& g1 = robot::g1_model();
  const int lsr = joint("left_shoulder_roll_joint");
  const double bound = 0.2 + g1.joints[lsr].effort_limit / kSonicShoulderKp;  // 0.2 + 25 / 14.25
  EXPECT_NEAR(bound, 1.954, 1e-3);
  robot::MotorCommand c = standing_command();
  c.kp[lsr] = kSonicShoulderKp;
  {
    SafetyMonitor m(g1);
    c.q[lsr] = g1.joints[lsr].upper + bound - 0.01;
    EXPECT_EQ(m.check_command(c, 0), Fault::kNone) << m.detail();
    c.q[lsr] = g1.joints[lsr].upper + bound + 0.01;
    EXPECT_EQ(m.check_command(c, 0), Fault::kTargetOutOfRange);
    EXPECT_NE(m.detail().find("left_shoulder_roll_joint"), std::string::npos) << m.detail();
  }
  {
    SafetyMonitor m(g1);
    c.q[lsr] = g1.joints[lsr].lower - bound - 0.01;
    EXPECT_EQ(m.check_command(c, 0), Fault::kTargetOutOfRange);
  }
  // A stiffer gain explains less: with kp 100 the same target is far beyond 0.2 + 0.25.
  {
    SafetyMonitor m(g1);
    c.kp[lsr] = 100.0;
    c.q[lsr] = g1.joints[lsr].upper + 0.2 + 0.25 + 0.01;
    EXPECT_EQ(m.check_command(c, 0), Fault::kTargetOutOfRange);
  }
  // kp 0: the target has no effect, no range check.
  {
    SafetyMonitor m(g1);
    c.kp[lsr] = 0.0;
    c.q[lsr] = g1.joints[lsr].upper + 10.0;
    EXPECT_EQ(m.check_command(c, 0), Fault::kNone);
  }
  // An unknown (infinite) effort limit: no bound.
  {
    robot::RobotModel model = g1;
    model.joints[lsr].effort_limit = std::numeric_limits<double>::infinity();
    SafetyMonitor m(model);
    c.kp[lsr] = kSonicShoulderKp;
    c.q[lsr] = g1.joints[lsr].upper + 10.0;
    EXPECT_EQ(m.check_command(c, 0), Fault::kNone);
  }
}

TEST(Safety, WithinLimitsJudgesTheRawCommandAndGuardFixesIt) {
  const robot::RobotModel& g1 = robot::g1_model();
  const int lsr = joint("left_shoulder_roll_joint");
  SafetyMonitor m(g1);
  robot::MotorCommand raw = standing_command();
  raw.kp[lsr] = kSonicShoulderKp;
  raw.q[lsr] = 2.53;  // legitimate (no fault) but outside the range
  EXPECT_EQ(m.check_command(raw, 0), Fault::kNone);
  std::string why;
  EXPECT_FALSE(m.within_limits(raw, &why));
  EXPECT_NE(why.find("left_shoulder_roll_joint"), std::string::npos) << why;
  robot::MotorCommand sent = raw;
  EXPECT_EQ(m.guard(&sent), 1);
  EXPECT_TRUE(m.within_limits(sent));
  EXPECT_DOUBLE_EQ(sent.q[lsr], 2.2515);
  EXPECT_EQ(m.guard(&sent), 0);  // idempotent
  // within_limits() is exactly "guard() would change nothing", field by field.
  auto agrees = [&](robot::MotorCommand c) {
    const bool ok = m.within_limits(c);
    return ok == (m.guard(&c) == 0);
  };
  robot::MotorCommand c = standing_command();
  EXPECT_TRUE(agrees(c));
  c.kp[3] = 600;
  EXPECT_TRUE(agrees(c));
  c = standing_command();
  c.kd[4] = -1;
  EXPECT_TRUE(agrees(c));
  c = standing_command();
  c.dq[5] = 1e3;
  EXPECT_TRUE(agrees(c));
  c = standing_command();
  c.tau[6] = 1e3;
  EXPECT_TRUE(agrees(c));
  c = standing_command();
  c.q.conservativeResize(20);
  EXPECT_FALSE(m.within_limits(c));
  m.guard(&c);
  EXPECT_TRUE(m.within_limits(c));
}

TEST(Safety, GuardClampsTorqueToEffortLimits) {
  const robot::RobotModel& g1 = robot::g1_model();
  const int lsr = joint("left_shoulder_roll_joint"), hip = joint("left_hip_pitch_joint");
  SafetyMonitor m(g1);
  robot::MotorCommand c = standing_command();
  c.tau[lsr] = 100.0;
  c.tau[hip] = -500.0;
  EXPECT_FALSE(m.within_limits(c));
  EXPECT_EQ(m.guard(&c), 2);
  EXPECT_DOUBLE_EQ(c.tau[lsr], g1.joints[lsr].effort_limit);   // 25 N m
  EXPECT_DOUBLE_EQ(c.tau[hip], -g1.joints[hip].effort_limit);  // -88 N m
  EXPECT_TRUE(m.within_limits(c));
  c.tau[lsr] = 20.0;  // inside: untouched
  EXPECT_EQ(m.guard(&c), 0);
  EXPECT_DOUBLE_EQ(c.tau[lsr], 20.0);
  c.tau[lsr] = std::nan("");
  m.guard(&c);
  EXPECT_EQ(c.tau[lsr], 0.0);
}

TEST(Safety, TargetsFarOutOfRangeTripAndGuardClampsEverything) {
  const robot::RobotModel& g1 = robot::g1_model();
  const JointGains g = g1_gains(g1);
  SafetyMonitor m(g1);
  robot::MotorCommand c = action_to_command(g, Eigen::VectorXd::Zero(29));
  c.q[5] = g1.joints[5].upper + 0.1;  // within the tolerance: clamped, no fault
  EXPECT_EQ(m.check_command(c, 0), Fault::kNone);
  EXPECT_FALSE(m.within_limits(c));
  EXPECT_GT(m.guard(&c), 0);
  EXPECT_TRUE(m.within_limits(c));
  EXPECT_DOUBLE_EQ(c.q[5], g1.joints[5].upper);
  // Beyond tolerance + effort / kp: a fault.
  c.q[18] = g1.joints[18].lower - 0.2 - g1.joints[18].effort_limit / c.kp[18] - 0.05;
  EXPECT_EQ(m.check_command(c, 0.02), Fault::kTargetOutOfRange);
  // Whatever comes in, guard() sends nothing outside the limits.
  robot::MotorCommand bad = c;
  bad.q.setConstant(std::nan(""));
  bad.kp.setConstant(-5);
  bad.kd.setConstant(INFINITY);
  bad.tau.setConstant(-INFINITY);
  m.guard(&bad);
  EXPECT_TRUE(m.within_limits(bad));
  EXPECT_GE(bad.kp.minCoeff(), 0.0);
  // Damping: no stiffness, kd 8, positions inside the range.
  robot::LowState s = standing_state(0);
  s.q[18] = 9.0;
  const robot::MotorCommand d = m.damping_command(s);
  EXPECT_EQ(d.kp.norm(), 0.0);
  EXPECT_EQ(d.tau.norm(), 0.0);
  EXPECT_DOUBLE_EQ(d.kd[0], 8.0);
  EXPECT_TRUE(m.within_limits(d));
}

TEST(Safety, EveryFaultHasItsOwnName) {
  std::set<std::string> names;
  for (int f = static_cast<int>(Fault::kNone); f <= static_cast<int>(Fault::kCorruptState); ++f) {
    const std::string name = fault_name(static_cast<Fault>(f));
    EXPECT_NE(name, "?") << f;
    EXPECT_TRUE(names.insert(name).second) << name;
  }
  EXPECT_EQ(names.size(), 16u);
}

}  // namespace
}  // namespace sh::control
