// How well the measured joints follow the reference, per joint group, as the closed loop and the
// deploy tool both report it: at each control tick the measured angles against that tick's
// reference target (window[0]) while references are active and the robot is not in damping.
// Legs are compared with their reference too, and their distance from the standing pose is kept
// apart (the balance work a controller does).
#pragma once

#include <map>
#include <string>

#include <Eigen/Core>

#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"

namespace sh::control {

struct GroupError {
  double rms = 0, max = 0;
  long samples = 0;
};

class TrackingAccumulator {
 public:
  explicit TrackingAccumulator(const JointGains& gains);
  // One tick: measured q against the target (ignored when the target is not finite).
  void add(const Eigen::VectorXd& q, const RefFrame& target);
  std::map<std::string, GroupError> groups() const;  // "arms", "waist", "legs"
  Eigen::VectorXd joint_rms() const;                  // per joint (zero before any sample)
  double leg_posture_rms() const;                     // legs from the default pose [rad]
  long samples() const { return samples_; }

 private:
  const JointGains& gains_;
  Eigen::VectorXd sq_;
  long samples_ = 0;
  double leg_sq_ = 0;
  long leg_samples_ = 0;
  std::map<std::string, GroupError> groups_;
  std::map<std::string, double> group_sq_;
};

}  // namespace sh::control
