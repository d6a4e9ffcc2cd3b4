// Tracking error per joint group (tracking.h).
#include "sh/control/tracking.h"

#include <algorithm>
#include <cmath>

namespace sh::control {

TrackingAccumulator::TrackingAccumulator(const JointGains& gains)
    : gains_(gains), sq_(Eigen::VectorXd::Zero(gains.kp.size())) {
  for (const char* g : {"arms", "waist", "legs"}) groups_[g] = GroupError{}, group_sq_[g] = 0;
}

void TrackingAccumulator::add(const Eigen::VectorXd& q, const RefFrame& target) {
  if (!target.q.allFinite() || q.size() != sq_.size() || target.q.size() != sq_.size()) return;
  const Eigen::VectorXd err = q - target.q;
  sq_ += err.cwiseAbs2();
  ++samples_;
  for (int j = 0; j < err.size(); ++j) {
    if (gains_.group[j] == JointGroup::kLegs) {
      leg_sq_ += std::pow(q[j] - gains_.default_q[j], 2);
      ++leg_samples_;
    }
    const char* name = group_name(gains_.group[j]);
    GroupError& g = groups_[name];
    group_sq_[name] += err[j] * err[j];
    g.max = std::max(g.max, std::abs(err[j]));
    ++g.samples;
  }
}

std::map<std::string, GroupError> TrackingAccumulator::groups() const {
  std::map<std::string, GroupError> out = groups_;
  for (auto& [name, g] : out)
    if (g.samples > 0) g.rms = std::sqrt(group_sq_.at(name) / g.samples);
  return out;
}

Eigen::VectorXd TrackingAccumulator::joint_rms() const {
  return samples_ > 0 ? Eigen::VectorXd((sq_ / samples_).cwiseSqrt()) : Eigen::VectorXd::Zero(sq_.size());
}

double TrackingAccumulator::leg_posture_rms() const {
  return leg_samples_ > 0 ? std::sqrt(leg_sq_ / leg_samples_) : 0.0;
}

}  // namespace sh::control
