// The safety monitor between the controller and the motors.
//
// Any of: stale state (no new LowState for longer than max_state_age_s), a joint faster than
// its velocity limit, NaN / infinite values in the state, the references or the targets, a
// target further outside its joint's range than target_tolerance_rad, or a fall (pelvis tilt
// from the IMU beyond max_tilt_rad) latches damping: kp = 0, kd = damping_kd on every joint,
// no torque (unitree_rl_gym's damping state, robot-side.md 3.1). The state checks run on every
// 500 Hz command period, so damping starts within one PD period of the fault being visible
// (and a stale state within max_state_age_s + one period), well inside one 20 ms control period.
//
// guard() is the last step before a command leaves the controller: it clamps every position
// target into the joint's range (minus margin_rad), clamps gains to [0, max] and zeroes non-
// finite values, so no command outside the joint limits is ever sent, whatever came before.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/control/reference.h"
#include "sh/robot/model.h"
#include "sh/sim/robot_io.h"

namespace sh::control {

enum class Fault { kNone, kStaleState, kJointSpeed, kNonFiniteState, kNonFiniteReference, kNonFiniteTarget,
                   kTargetOutOfRange, kFall };
const char* fault_name(Fault f);

struct SafetyOptions {
  double max_state_age_s = 0.01;     // 5 missed 500 Hz states
  double velocity_factor = 1.0;      // allowed |dq| = factor * joint velocity limit
  double target_tolerance_rad = 0.2; // targets beyond the range by more than this: a fault
  double margin_rad = 0.0;           // guard() clamps into [lower + margin, upper - margin]
  double max_tilt_rad = 0.7;         // pelvis tilt counted as a fall (~40 degrees)
  double damping_kd = 8.0;
  double max_kp = 500.0, max_kd = 50.0;
};

class SafetyMonitor {
 public:
  SafetyMonitor(const robot::RobotModel& model, SafetyOptions options = {});

  // Every command period: the latest state and the controller's clock.
  Fault check_state(const sim::LowState& state, double now);
  // Every control tick: the reference window and the controller's targets (before guard()).
  Fault check_reference(const QueueOutput& refs, double now);
  Fault check_command(const sim::MotorCommand& cmd, double now);

  bool damping() const { return fault_ != Fault::kNone; }
  Fault fault() const { return fault_; }
  double fault_time() const { return fault_time_; }
  const std::string& detail() const { return detail_; }
  void clear();  // operator reset

  // kp 0, kd damping_kd, q = the measured position clamped into range.
  sim::MotorCommand damping_command(const sim::LowState& state) const;
  // Clamps in place; returns how many entries were changed.
  int guard(sim::MotorCommand* cmd) const;
  // True if every entry is finite and every position target within the range (minus margin).
  bool within_limits(const sim::MotorCommand& cmd) const;

  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

 private:
  Fault trip(Fault f, double now, std::string detail);

  SafetyOptions options_;
  std::vector<std::string> names_;
  Eigen::VectorXd lower_, upper_, vmax_;
  Fault fault_ = Fault::kNone;
  double fault_time_ = -1;
  std::string detail_;
};

// Pelvis tilt (angle between its z axis and world up) from an IMU quaternion (w x y z).
double tilt_from_quat(const Eigen::Vector4d& q);

}  // namespace sh::control
