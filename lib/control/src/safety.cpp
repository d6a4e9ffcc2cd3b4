// The safety monitor: fault checks latch damping; guard() enforces joint limits on every command.
#include "sh/control/safety.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sh::control {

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
  }
  return "?";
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
  for (int j = 0; j < n; ++j) {
    names_.push_back(model.joints[j].name);
    if (!std::isfinite(vmax_[j])) vmax_[j] = 40.0;  // unknown: a generous default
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

Fault SafetyMonitor::check_state(const sim::LowState& s, double now) {
  if (fault_ != Fault::kNone) return fault_;
  if (!(now - s.time <= options_.max_state_age_s))
    return trip(Fault::kStaleState, now, "no new state for " + std::to_string(now - s.time) + " s");
  if (!s.q.allFinite() || !s.dq.allFinite() || !s.imu_quat.allFinite() || !s.imu_gyro.allFinite())
    return trip(Fault::kNonFiniteState, now, "state holds NaN or infinite values");
  for (int j = 0; j < s.dq.size(); ++j)
    if (std::abs(s.dq[j]) > vmax_[j])
      return trip(Fault::kJointSpeed, now, names_[j] + " at " + std::to_string(s.dq[j]) + " rad/s (limit " +
                                               std::to_string(vmax_[j]) + ")");
  const double tilt = tilt_from_quat(s.imu_quat);
  if (tilt > options_.max_tilt_rad) return trip(Fault::kFall, now, "pelvis tilt " + std::to_string(tilt) + " rad");
  return fault_;
}

Fault SafetyMonitor::check_reference(const QueueOutput& refs, double now) {
  if (fault_ != Fault::kNone) return fault_;
  for (std::size_t k = 0; k < refs.window.size(); ++k) {
    const RefFrame& f = refs.window[k];
    if (!f.q.allFinite() || !f.dq.allFinite() || !f.root_rot.allFinite() || !f.root_pos.allFinite())
      return trip(Fault::kNonFiniteReference, now, "reference window frame " + std::to_string(k) + " holds NaN");
  }
  return fault_;
}

Fault SafetyMonitor::check_command(const sim::MotorCommand& c, double now) {
  if (fault_ != Fault::kNone) return fault_;
  if (!c.q.allFinite() || !c.dq.allFinite() || !c.kp.allFinite() || !c.kd.allFinite() || !c.tau.allFinite())
    return trip(Fault::kNonFiniteTarget, now, "controller produced NaN or infinite targets");
  for (int j = 0; j < c.q.size(); ++j) {
    const double tol = options_.target_tolerance_rad;
    if (c.q[j] < lower_[j] - tol || c.q[j] > upper_[j] + tol)
      return trip(Fault::kTargetOutOfRange, now, names_[j] + " target " + std::to_string(c.q[j]) + " outside [" +
                                                     std::to_string(lower_[j]) + ", " + std::to_string(upper_[j]) + "]");
  }
  return fault_;
}

sim::MotorCommand SafetyMonitor::damping_command(const sim::LowState& state) const {
  const int n = static_cast<int>(lower_.size());
  sim::MotorCommand c = sim::MotorCommand::zero(n);
  for (int j = 0; j < n; ++j) {
    const double q = j < state.q.size() && std::isfinite(state.q[j]) ? state.q[j] : 0.5 * (lower_[j] + upper_[j]);
    c.q[j] = std::clamp(q, lower_[j] + options_.margin_rad, upper_[j] - options_.margin_rad);
    c.kd[j] = options_.damping_kd;
  }
  return c;
}

int SafetyMonitor::guard(sim::MotorCommand* c) const {
  int changed = 0;
  const int n = static_cast<int>(lower_.size());
  auto fix = [&](double& v, double lo, double hi, double fallback) {
    double w = std::isfinite(v) ? std::clamp(v, lo, hi) : fallback;
    if (w != v) {
      v = w;
      ++changed;
    }
  };
  for (int j = 0; j < n; ++j) {
    const double lo = lower_[j] + options_.margin_rad, hi = upper_[j] - options_.margin_rad;
    fix(c->q[j], lo, hi, std::clamp(0.0, lo, hi));
    fix(c->kp[j], 0.0, options_.max_kp, 0.0);
    fix(c->kd[j], 0.0, options_.max_kd, options_.damping_kd);
    fix(c->dq[j], -vmax_[j], vmax_[j], 0.0);
    fix(c->tau[j], -1e3, 1e3, 0.0);
  }
  return changed;
}

bool SafetyMonitor::within_limits(const sim::MotorCommand& c) const {
  for (int j = 0; j < c.q.size(); ++j) {
    if (!std::isfinite(c.q[j]) || !std::isfinite(c.kp[j]) || !std::isfinite(c.kd[j]) || !std::isfinite(c.tau[j]) ||
        !std::isfinite(c.dq[j]))
      return false;
    if (c.q[j] < lower_[j] + options_.margin_rad - 1e-12 || c.q[j] > upper_[j] - options_.margin_rad + 1e-12) return false;
  }
  return true;
}

}  // namespace sh::control
