// The safety monitor: fault checks latch damping; guard() enforces joint limits on every command.
#include "sh/control/safety.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sh::control {

namespace {

// Fallback |dq| limit for joints whose model gives none (e.g. an MJCF without velocity limits).
constexpr double kFallbackVelocityLimit = 40.0;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string hex(unsigned v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

const char* fault_name(Fault f) {
  switch (f) {
    case Fault::kNone: return "none";
    case Fault::kStaleState: return "stale_state";
    case Fault::kJointSpeed: return "joint_speed";
    case Fault::kNonFiniteState: return "nonfinite_state";
    case Fault::kNonFiniteReference: return "nonfinite_reference";
    case Fault::kNonFiniteTarget: return "nonfinite_target";
    case Fault::kTargetOutOfRange: return "target_out_of_range";
    case Fault::kFall: return "fall";
    case Fault::kReferenceOutOfRange: return "reference_out_of_range";
    case Fault::kStaleCommand: return "stale_command";
    case Fault::kEstop: return "estop";
    case Fault::kMotorError: return "motor_error";
    case Fault::kOverTemperature: return "over_temperature";
    case Fault::kModeMachine: return "mode_machine";
    case Fault::kSizeMismatch: return "size_mismatch";
    case Fault::kCorruptState: return "corrupt_state";
  }
  return "?";
}

SafetyOptions hardware_safety() { return SafetyOptions{}; }

SafetyOptions simulation_safety() {
  SafetyOptions o;
  o.max_state_age_s = 0.01;  // 5 missed 500 Hz states
  return o;
}

double tilt_from_quat(const Eigen::Vector4d& q) {
  // z-axis of the body in the world: third column of R(q); its z component is cos(tilt).
  const double n2 = q.squaredNorm();
  if (!(n2 > 0)) return M_PI;
  const double x = q[1], y = q[2];
  const double zz = 1 - 2 * (x * x + y * y) / n2;
  return std::acos(std::clamp(zz, -1.0, 1.0));
}

SafetyMonitor::SafetyMonitor(const robot::RobotModel& model, SafetyOptions options) : options_(options) {
  const int n = model.nq();
  lower_ = model.lower_limits();
  upper_ = model.upper_limits();
  vmax_ = model.velocity_limits() * options_.velocity_factor;
  effort_ = model.effort_limits().cwiseAbs();
  for (int j = 0; j < n; ++j) {
    names_.push_back(model.joints[j].name);
    // A joint without a (finite) velocity limit gets a generous 40 rad/s. This is a fallback,
    // not a limit anyone measured: the built-in G1 model has URDF limits on every joint, and
    // the simulator supplies them on every path (also for an official MJCF that lacks them).
    if (!std::isfinite(vmax_[j]) || !(vmax_[j] > 0)) vmax_[j] = kFallbackVelocityLimit;
    if (std::isnan(effort_[j])) effort_[j] = std::numeric_limits<double>::infinity();  // unknown
  }
}

Fault SafetyMonitor::trip(Fault f, double now, std::string detail) {
  if (fault_ == Fault::kNone) {
    fault_ = f;
    fault_time_ = now;
    detail_ = std::move(detail);
  }
  return fault_;
}

void SafetyMonitor::clear() {
  fault_ = Fault::kNone;
  fault_time_ = -1;
  detail_.clear();
}

void SafetyMonitor::estop(double now, const std::string& source) { trip(Fault::kEstop, now, "e-stop from " + source); }

void SafetyMonitor::report_fault(Fault f, double now, const std::string& detail) {
  if (f != Fault::kNone) trip(f, now, detail);
}

Fault SafetyMonitor::check_command_age(double last_command_time, double now) {
  if (fault_ != Fault::kNone) return fault_;
  const double age = now - last_command_time;
  if (!(age <= options_.max_command_age_s))
    return trip(Fault::kStaleCommand, now,
                "no new controller command for " + num(age) + " s (limit " + num(options_.max_command_age_s) + " s)");
  return fault_;
}

Fault SafetyMonitor::check_state(const robot::LowState& s, double now) {
  if (fault_ != Fault::kNone) return fault_;
  const int n = static_cast<int>(names_.size());
  const double age = now - s.received;
  if (!(age <= options_.max_state_age_s))
    return trip(Fault::kStaleState, now,
                "no new state for " + num(age) + " s (limit " + num(options_.max_state_age_s) + " s)");
  auto optional_ok = [n](Eigen::Index size) { return size == 0 || size == n; };
  if (s.q.size() != n || s.dq.size() != n || !optional_ok(s.temperature.size()) || !optional_ok(s.motor_error.size()))
    return trip(Fault::kSizeMismatch, now,
                "state has q " + std::to_string(s.q.size()) + ", dq " + std::to_string(s.dq.size()) +
                    ", temperature " + std::to_string(s.temperature.size()) + ", motor_error " +
                    std::to_string(s.motor_error.size()) + " entries for " + std::to_string(n) + " joints");
  if (!s.q.allFinite() || !s.dq.allFinite() || !s.imu_quat.allFinite() || !s.imu_gyro.allFinite() ||
      !s.temperature.allFinite())
    return trip(Fault::kNonFiniteState, now, "state holds NaN or infinite values");
  if (options_.expected_mode_machine != 0 && s.mode_machine != options_.expected_mode_machine)
    return trip(Fault::kModeMachine, now,
                "robot reports mode_machine " + std::to_string(s.mode_machine) + ", expected " +
                    std::to_string(options_.expected_mode_machine));
  for (int j = 0; j < s.motor_error.size(); ++j)
    if (s.motor_error[j] != 0)
      return trip(Fault::kMotorError, now,
                  names_[j] + " motor error " + hex(static_cast<unsigned>(s.motor_error[j])) + " (" +
                      std::to_string(s.motor_error[j]) + ")");
  for (int j = 0; j < s.temperature.size(); ++j)
    if (s.temperature[j] >= options_.max_temperature_c)
      return trip(Fault::kOverTemperature, now,
                  names_[j] + " at " + num(s.temperature[j]) + " C (limit " + num(options_.max_temperature_c) + " C)");
  for (int j = 0; j < n; ++j)
    if (std::abs(s.dq[j]) > vmax_[j])
      return trip(Fault::kJointSpeed, now, names_[j] + " at " + num(s.dq[j]) + " rad/s (limit " + num(vmax_[j]) + ")");
  const double tilt = tilt_from_quat(s.imu_quat);
  if (tilt > options_.max_tilt_rad) return trip(Fault::kFall, now, "pelvis tilt " + num(tilt) + " rad");
  return fault_;
}

Fault SafetyMonitor::check_reference(const QueueOutput& refs, double now) {
  if (fault_ != Fault::kNone) return fault_;
  const int n = static_cast<int>(names_.size());
  const double tol = options_.target_tolerance_rad;
  for (std::size_t k = 0; k < refs.window.size(); ++k) {
    const RefFrame& f = refs.window[k];
    if (f.q.size() != n || f.dq.size() != n)
      return trip(Fault::kSizeMismatch, now,
                  "reference window frame " + std::to_string(k) + " has q " + std::to_string(f.q.size()) + ", dq " +
                      std::to_string(f.dq.size()) + " entries for " + std::to_string(n) + " joints");
    if (!f.q.allFinite() || !f.dq.allFinite() || !f.root_rot.allFinite() || !f.root_pos.allFinite())
      return trip(Fault::kNonFiniteReference, now, "reference window frame " + std::to_string(k) + " holds NaN");
    for (int j = 0; j < n; ++j)
      if (f.q[j] < lower_[j] - tol || f.q[j] > upper_[j] + tol)
        return trip(Fault::kReferenceOutOfRange, now,
                    names_[j] + " reference " + num(f.q[j]) + " (window frame " + std::to_string(k) + ") outside [" +
                        num(lower_[j]) + ", " + num(upper_[j]) + "] by more than " + num(tol) + " rad");
  }
  return fault_;
}

Fault SafetyMonitor::check_command(const robot::MotorCommand& c, double now) {
  if (fault_ != Fault::kNone) return fault_;
  const int n = static_cast<int>(names_.size());
  if (c.q.size() != n || c.dq.size() != n || c.kp.size() != n || c.kd.size() != n || c.tau.size() != n)
    return trip(Fault::kSizeMismatch, now, "command does not have " + std::to_string(n) + " entries per field");
  if (!c.q.allFinite() || !c.dq.allFinite() || !c.kp.allFinite() || !c.kd.allFinite() || !c.tau.allFinite())
    return trip(Fault::kNonFiniteTarget, now, "controller produced NaN or infinite targets");
  for (int j = 0; j < n; ++j) {
    // kp <= 0: the position target has no effect (a negative kp is clamped to 0 by guard()).
    if (!(c.kp[j] > 0)) continue;
    // The largest offset from the range a feasible torque explains; inf for an unknown limit.
    const double feed_forward = effort_[j] / c.kp[j];
    const double allowed = options_.target_tolerance_rad + feed_forward;
    if (c.q[j] < lower_[j] - allowed || c.q[j] > upper_[j] + allowed)
      return trip(Fault::kTargetOutOfRange, now,
                  names_[j] + " target " + num(c.q[j]) + " outside [" + num(lower_[j]) + ", " + num(upper_[j]) +
                      "] by more than " + num(options_.target_tolerance_rad) + " + effort/kp " + num(feed_forward) +
                      " rad");
  }
  return fault_;
}

void SafetyMonitor::clamp_range(int j, double* lo, double* hi) const {
  *lo = lower_[j] + options_.margin_rad;
  *hi = upper_[j] - options_.margin_rad;
  if (*lo > *hi) *lo = *hi = 0.5 * (lower_[j] + upper_[j]);  // a margin wider than the range
}

robot::MotorCommand SafetyMonitor::damping_command(const robot::LowState& state) const {
  const int n = static_cast<int>(lower_.size());
  robot::MotorCommand c = robot::MotorCommand::zero(n);
  for (int j = 0; j < n; ++j) {
    double lo, hi;
    clamp_range(j, &lo, &hi);
    const double mid = 0.5 * (lower_[j] + upper_[j]);
    const double q = j < state.q.size() && std::isfinite(state.q[j]) ? state.q[j] : std::isfinite(mid) ? mid : 0.0;
    c.q[j] = std::clamp(q, lo, hi);
    c.kd[j] = std::clamp(options_.damping_kd, 0.0, options_.max_kd);
  }
  return c;
}

int SafetyMonitor::guard(robot::MotorCommand* c) const {
  int changed = 0;
  const int n = static_cast<int>(lower_.size());
  const double kd_fallback = std::clamp(options_.damping_kd, 0.0, options_.max_kd);
  // Wrong lengths: resize, the new entries marked NaN so the loop below replaces them.
  for (Eigen::VectorXd* v : {&c->q, &c->dq, &c->kp, &c->kd, &c->tau}) {
    if (v->size() == n) continue;
    const Eigen::Index old = v->size();
    v->conservativeResize(n);
    if (old < n) v->tail(n - old).setConstant(std::numeric_limits<double>::quiet_NaN());
    changed += static_cast<int>(std::abs(n - old));
  }
  auto fix = [&](double& v, double lo, double hi, double fallback) {
    const double w = std::isfinite(v) ? std::clamp(v, lo, hi) : fallback;
    if (w != v) {
      v = w;
      ++changed;
    }
  };
  for (int j = 0; j < n; ++j) {
    double lo, hi;
    clamp_range(j, &lo, &hi);
    fix(c->q[j], lo, hi, std::clamp(0.0, lo, hi));
    fix(c->kp[j], 0.0, options_.max_kp, 0.0);
    fix(c->kd[j], 0.0, options_.max_kd, kd_fallback);
    fix(c->dq[j], -vmax_[j], vmax_[j], 0.0);
    fix(c->tau[j], -effort_[j], effort_[j], 0.0);  // unknown (inf) effort limit: finite values pass
  }
  return changed;
}

bool SafetyMonitor::within_limits(const robot::MotorCommand& c, std::string* why) const {
  const int n = static_cast<int>(lower_.size());
  auto fail = [why](std::string msg) {
    if (why) *why = std::move(msg);
    return false;
  };
  if (c.q.size() != n || c.dq.size() != n || c.kp.size() != n || c.kd.size() != n || c.tau.size() != n)
    return fail("command does not have " + std::to_string(n) + " entries per field");
  auto inside = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  for (int j = 0; j < n; ++j) {
    double lo, hi;
    clamp_range(j, &lo, &hi);
    if (!inside(c.q[j], lo, hi))
      return fail(names_[j] + " q " + num(c.q[j]) + " outside [" + num(lo) + ", " + num(hi) + "]");
    if (!inside(c.kp[j], 0.0, options_.max_kp))
      return fail(names_[j] + " kp " + num(c.kp[j]) + " outside [0, " + num(options_.max_kp) + "]");
    if (!inside(c.kd[j], 0.0, options_.max_kd))
      return fail(names_[j] + " kd " + num(c.kd[j]) + " outside [0, " + num(options_.max_kd) + "]");
    if (!inside(c.dq[j], -vmax_[j], vmax_[j]))
      return fail(names_[j] + " dq " + num(c.dq[j]) + " beyond +-" + num(vmax_[j]) + " rad/s");
    if (!inside(c.tau[j], -effort_[j], effort_[j]))
      return fail(names_[j] + " tau " + num(c.tau[j]) + " beyond +-" + num(effort_[j]) + " N m");
  }
  return true;
}

}  // namespace sh::control
