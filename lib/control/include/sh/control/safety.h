// The safety monitor between the controller and the motors.
//
// Any fault latches damping: kp = 0, kd = damping_kd on every joint, no torque (unitree_rl_gym's
// damping state, robot-side.md 3.1) until the operator calls clear(). The first fault is kept
// (fault(), fault_time(), detail()); later ones do not overwrite it. The faults:
//
//  * check_state (every 500 Hz command period, on the latest LowState):
//      stale state        now - state.received > max_state_age_s (host receive time, so robot and
//                         host clocks are never compared; the simulator stamps received = time)
//      size mismatch      q / dq not one entry per joint, or a non-empty optional vector
//                         (temperature, motor_error) of the wrong length
//      non-finite state   NaN / inf in q, dq, the IMU quaternion or gyro, or a temperature
//      mode_machine       state.mode_machine != expected_mode_machine (only when that is non-zero)
//      motor error        a non-zero MotorState_.motorstate on any joint (motor_error non-empty)
//      over-temperature   a motor at or above max_temperature_c (temperature non-empty)
//      joint speed        |dq| above velocity_factor * the joint's velocity limit
//      fall               pelvis tilt from the IMU beyond max_tilt_rad
//  * check_reference (every control tick, on the whole reference window):
//      non-finite reference, or a reference joint angle outside the hardware range by more than
//      target_tolerance_rad (kReferenceOutOfRange, joint and frame named).
//  * check_command (every control tick, on the controller's RAW targets, before guard()):
//      non-finite targets, or a position target outside the range by more than
//      target_tolerance_rad + effort_limit / kp. Controllers fold gravity and kd * dq_ref feed-
//      forward into the target (q_cmd = q_ref + tau_ff / kp), and any offset up to
//      effort_limit / kp can be a torque the motor can really produce, so only a target no
//      feasible torque explains is a fault. kp == 0 (the target has no effect) or an unknown
//      (infinite) effort limit: no range check for that joint. The reference itself is range-
//      checked by check_reference, with the tight tolerance.
//  * check_command_age (every command period): the controller's last command older than
//      max_command_age_s (a slow or hung controller whose target the 500 Hz writer would repeat).
//  * estop (any time, from the loop thread): the operator's e-stop, with its source named.
//  * report_fault: a fault the transport found (corrupt states), latched the same way.
//
// Timing: with the state checks on every command period, damping starts within one PD period of
// a fault being visible (a stale state within max_state_age_s + one period). The defaults are
// for hardware over DDS (100 ms stale threshold; SONIC uses 500 ms, 10 ms false-trips on
// jitter); simulation_safety() keeps the simulator's tight 10 ms.
//
// guard() is the last step before a command leaves the controller: it clamps every position
// target into the joint's range (minus margin_rad), gains into [0, max], dq into the velocity
// limit, tau into the effort limit, and replaces non-finite values, so no command outside the
// limits is ever sent, whatever came before. within_limits() tells whether guard() would change
// anything; call it on the raw command to count commands that needed clamping.
//
// Not thread-safe: call everything (estop included) from the thread that owns the monitor; an
// input thread (gamepad, keyboard) should hand the e-stop over, e.g. through an atomic flag.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/control/reference.h"
#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

enum class Fault {
  kNone,
  kStaleState,
  kJointSpeed,
  kNonFiniteState,
  kNonFiniteReference,
  kNonFiniteTarget,
  kTargetOutOfRange,     // a target beyond range + tolerance + effort_limit / kp
  kFall,
  kReferenceOutOfRange,  // a reference frame beyond range + tolerance
  kStaleCommand,         // no new controller command for max_command_age_s
  kEstop,                // operator e-stop
  kMotorError,           // non-zero motor error code
  kOverTemperature,      // motor at or above max_temperature_c
  kModeMachine,          // the robot reports another G1 variant than expected
  kSizeMismatch,         // a state, reference or command without one entry per joint
  kCorruptState,         // the link delivers states that fail their CRC (report_fault)
};
// A stable snake_case name for every fault ("none", "stale_state", ..., "size_mismatch").
const char* fault_name(Fault f);

struct SafetyOptions {
  double max_state_age_s = 0.1;      // now - state.received; hardware default (DDS jitter)
  double max_command_age_s = 0.06;   // now - last controller command: 3 control periods at 50 Hz
  double velocity_factor = 1.0;      // allowed |dq| = factor * joint velocity limit
  double target_tolerance_rad = 0.2; // references beyond the range by more than this: a fault
                                     // (targets: this + effort_limit / kp)
  double margin_rad = 0.0;           // guard() clamps into [lower + margin, upper - margin]
  double max_tilt_rad = 0.7;         // pelvis tilt counted as a fall (~40 degrees)
  double max_temperature_c = 90.0;   // motor temperature that trips (SONIC warns at 90 C)
  int expected_mode_machine = 0;     // LowState.mode_machine required (5 = g1_29dof_rev_1_0);
                                     // 0 = do not check
  double damping_kd = 8.0;
  double max_kp = 500.0, max_kd = 50.0;
};

// The hardware defaults (= SafetyOptions{}).
SafetyOptions hardware_safety();
// The simulator's options: the defaults with the tight 10 ms stale-state threshold (5 missed
// 500 Hz states; the simulated state is never late unless a test makes it so).
SafetyOptions simulation_safety();

class SafetyMonitor {
 public:
  // Ranges, velocity and effort limits from the model's joints (motor order).
  SafetyMonitor(const robot::RobotModel& model, SafetyOptions options = {});

  // Every command period: the latest state and the host clock (the one state.received is on).
  Fault check_state(const robot::LowState& state, double now);
  // Every control tick: the reference window (every frame is checked).
  Fault check_reference(const QueueOutput& refs, double now);
  // Every control tick: the controller's raw targets (before guard()).
  Fault check_command(const robot::MotorCommand& cmd, double now);
  // Every command period: when the controller last produced a command (before the first one:
  // when control started) and now, on the same clock.
  Fault check_command_age(double last_command_time, double now);
  // Operator e-stop: latches Fault::kEstop with "e-stop from <source>" (unless a fault is
  // already latched, which is kept as the cause).
  void estop(double now, const std::string& source);
  // A fault found outside the monitor (the DDS link's CRC check): latched like the others.
  void report_fault(Fault f, double now, const std::string& detail);

  bool damping() const { return fault_ != Fault::kNone; }
  Fault fault() const { return fault_; }
  double fault_time() const { return fault_time_; }
  const std::string& detail() const { return detail_; }
  void clear();  // operator reset

  // kp 0, kd damping_kd, q = the measured position clamped into range, dq = tau = 0.
  robot::MotorCommand damping_command(const robot::LowState& state) const;
  // Clamps in place (vectors of the wrong length are resized, new entries safe); returns how
  // many entries were changed. After it, within_limits() is true.
  int guard(robot::MotorCommand* cmd) const;
  // True if guard() would change nothing: one entry per joint, every entry finite, q within the
  // range (minus margin), kp in [0, max_kp], kd in [0, max_kd], |dq| <= velocity limit,
  // |tau| <= effort limit. If false and why != nullptr, *why names the first violation.
  bool within_limits(const robot::MotorCommand& cmd, std::string* why = nullptr) const;

  const SafetyOptions& options() const { return options_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& velocity_limits() const { return vmax_; }  // factor applied, fallback in
  const Eigen::VectorXd& effort_limits() const { return effort_; }  // inf: unknown (no bound)

 private:
  Fault trip(Fault f, double now, std::string detail);
  // [lower + margin, upper - margin] of joint j (its midpoint if the margin is wider).
  void clamp_range(int j, double* lo, double* hi) const;

  SafetyOptions options_;
  std::vector<std::string> names_;
  Eigen::VectorXd lower_, upper_, vmax_, effort_;
  Fault fault_ = Fault::kNone;
  double fault_time_ = -1;
  std::string detail_;
};

// Pelvis tilt (angle between its z axis and world up) from an IMU quaternion (w x y z).
double tilt_from_quat(const Eigen::Vector4d& q);

}  // namespace sh::control
