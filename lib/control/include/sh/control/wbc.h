// The built-in whole-body controller: a model-based balance law on the legs, reference tracking
// on the waist and arms, every output expressed as the paper's action (q_cmd = q_default +
// scale * a, per-joint kp / kd; no torque or velocity channel is used).
//
// Each 50 Hz tick, from the LowState only (joint encoders and the pelvis IMU; no base position):
//  * FK of the measured configuration in a world-aligned frame at the pelvis (lib/robot).
//  * Upper body (waist, arms): posture target = the reference a little ahead (lead_s, to make up
//    for the zero-order hold and the PD lag), plus the torque that holds the distal subtree
//    against gravity and the kd * dq_ref the driver's damping would otherwise cost, both folded
//    into the position target as tau / kp. Waist targets are limited to +-waist_limit_rad so
//    the torso cannot carry the CoM off the feet.
//  * Legs: posture target = the default standing pose; on top, the joint torques that make both
//    feet push the ground wrench that holds the robot's weight with its line of action through
//    the centre of mass, plus a PD law on the CoM's horizontal offset from the centre of the
//    support polygon (velocity from Jacobians relative to the feet): the feet-planted,
//    Jacobian-transpose form (tau = g_leg - J_foot^T W), split between the feet by where the CoM
//    is, again folded into the targets as tau / kp.
#pragma once

#include <Eigen/Core>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

struct WbcOptions {
  double com_kp = 40.0;          // [1/s^2] horizontal CoM stiffness
  double com_kd = 8.0;           // [1/s]
  double upright_kp = 0.0;       // [N m / rad] pelvis orientation moment (0: posture PD only)
  double upright_kd = 0.0;       // [N m s / rad]
  double horizontal_force = 0.0; // share of M * a_des mapped through the legs (0: CoP shift only)
  double lead_s = 0.02;          // reference look-ahead for the tracked joints
  double reference_fps = 50.0;   // spacing of window[0] and window[1] (window_step 1)
  double waist_limit_rad = 0.35;
  bool gravity_ff = true;        // subtree gravity torques on the tracked joints
  bool velocity_ff = true;       // kd * dq_ref on the tracked joints
  Eigen::Vector2d com_offset = Eigen::Vector2d::Zero();  // CoM target relative to the support centre
};

struct WbcDiagnostics {
  Eigen::Vector2d com_error = Eigen::Vector2d::Zero();  // CoM - target, horizontal [m]
  Eigen::Vector2d com_vel = Eigen::Vector2d::Zero();
  double left_share = 0.5;  // weight carried by the left foot
};

class WholeBodyController : public Controller {
 public:
  WholeBodyController(const robot::RobotModel& model, const JointGains& gains, WbcOptions options = {});

  // Action (hardware order, a = (q_cmd - default) / scale) for this tick.
  std::string name() const override { return "baseline"; }
  Eigen::VectorXd act(const robot::LowState& state, const QueueOutput& refs) override;
  const WbcDiagnostics& diagnostics() const { return diag_; }
  const WbcOptions& options() const { return options_; }

 private:
  const robot::RobotModel& model_;
  JointGains gains_;
  WbcOptions options_;
  robot::RobotData data_;
  int foot_[2];
  std::vector<int> leg_joints_[2];   // joint indices of each leg, pelvis -> foot
  Eigen::Vector3d sole_offset_;      // sole centre in the ankle roll frame
  std::vector<double> sub_mass_;
  std::vector<Eigen::Vector3d> sub_mom_;  // sum of m * c over the subtree
  Eigen::MatrixXd jac_, jac_com_, jac_foot_[2];
  WbcDiagnostics diag_;
};

}  // namespace sh::control
