// The G1's per-joint PD gains, default standing pose and action scales, as SONIC's deploy stack
// uses them (robot-side.md 3.2): kp = armature * w^2, kd = 2 * zeta * armature * w with
// w = 2 pi 10 rad/s, zeta = 2, armature per motor class; action scale 0.25 * effort / kp
// (double-5020 joints use the single 5020's scale). The action model is
// q_cmd = q_default + scale * a, dq_cmd = 0, tau_ff = 0.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

enum class JointGroup { kLegs, kWaist, kArms };
const char* group_name(JointGroup g);  // "legs", "waist", "arms"

struct JointGains {
  Eigen::VectorXd kp, kd;         // [N m / rad], [N m s / rad]
  Eigen::VectorXd action_scale;   // rad per unit action
  Eigen::VectorXd default_q;      // standing pose [rad]
  Eigen::VectorXd armature;       // motor-class armature [kg m^2]
  std::vector<std::string> motor_class;  // "7520-22", "7520-14", "5020", "2x5020", "4010"
  std::vector<JointGroup> group;
};

// For a model whose joints carry the G1's 29 names (any order): values in the model's joint
// order. Throws std::invalid_argument naming an unknown joint.
JointGains g1_gains(const robot::RobotModel& model);

// q_cmd = default + scale * a with the gains; dq = 0, tau = 0.
robot::MotorCommand action_to_command(const JointGains& gains, const Eigen::VectorXd& action);
// The inverse: a = (q_cmd - default) / scale.
Eigen::VectorXd command_to_action(const JointGains& gains, const Eigen::VectorXd& q_cmd);

}  // namespace sh::control
