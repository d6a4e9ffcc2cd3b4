// The whole-body tracker: task-space inverse dynamics, one constrained least-squares problem per
// 50 Hz tick, over the rigid-body dynamics MuJoCo computes (mass matrix, bias forces, Jacobians).
//
// Unknowns: the joint-space acceleration (35: floating base + 29 joints) and the contact forces
// at the official four points of each foot (24). Both feet stay planted:
//   equalities   the floating base's six rows of  M qdd + h = S' tau + Jc' f  (tau eliminated),
//                each foot's 6-D acceleration = 0 (minus a damping of any measured slip);
//   inequalities every point's force inside a friction pyramid with a minimum normal force
//                (so the centre of pressure stays inside the feet), and every joint torque
//                tau = M_a qdd + h_a - Jc_a' f inside its motor's effort limit;
//   objective    weighted tasks, each a PD law in acceleration with the reference's own
//                acceleration as feed-forward: the centre of mass over the feet (its target is
//                the reference's CoM relative to its feet, clamped into the support polygon
//                shrunk by a margin: motion that keeps the CoM over the feet is executed,
//                motion that would not is modified as little as possible), the pelvis height and
//                orientation relative to the feet, every one of the 29 joints (waist over its
//                full range), and small regularisers on forces and accelerations.
// The QP (qp.h) gives the joint torques; the motor command carries them as feed-forward, with
// the PD set to the state the solution reaches a control half-period ahead (where the command
// is on average in force) and the motor-class gains, so the drivers' 1 kHz PD keeps the
// motion between ticks.
//
// The base state comes from LowState alone: orientation and angular velocity from the pelvis
// IMU, position and linear velocity from the planted feet (soles on the floor, at rest).
//
// Recovery steps: when a push sends the capture point out of the feet, one foot lifts (its
// contact forces become zero, its rest constraint a minimum-jerk swing task with a 5 cm lift)
// and lands where the capture point will be at touchdown. The tracker does not follow the
// reference's own steps: a reference whose feet move is tracked from the planted feet.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

struct TsidOptions {
  // PD laws in acceleration: stiffness [1/s^2] and damping [1/s] per task; weights (the cost is
  // sum of weight^2 * |residual|^2).
  // Balance: the capture point converges to the CoM target at dcm_gain [1/s]; the centre of
  // pressure asked for stays cop_margin inside the feet.
  double dcm_gain = 3.0, cop_margin = 0.01, com_weight = 30.0;
  double cop_reach = 0.1;  // [m] how far past the feet the balance law may ask (hip strategy)
  double height_kp = 100.0, height_kd = 20.0, height_weight = 10.0;
  double orientation_kp = 100.0, orientation_kd = 20.0, orientation_weight = 1.0;
  double posture_kp = 150.0, posture_kd = 24.0;
  double arm_weight = 1.0, waist_weight = 1.0, leg_weight = 1.0;
  double max_posture_error = 0.5;    // [rad] joint and pelvis-orientation errors saturate here
  double force_weight = 1e-3;        // forces towards an even share of the weight
  double acceleration_weight = 1e-3; // all accelerations towards zero
  double foot_damping = 20.0;        // [1/s] on a measured foot slip
  double friction = 0.5;             // friction coefficient assumed (the floor's is higher)
  double min_normal_force = 2.0;     // [N] per contact point
  double support_margin = 0.03;      // [m] the CoM target stays this far inside the feet
  double anchor_tau_s = 1.0;         // [s] how slowly the reference's feet frame follows its steps
  double lead_s = 0.02;              // reference look-ahead (makes up for the hold and the PD lag)
  double reference_fps = 50.0;       // spacing of window[0] and window[1]
  double plan_ahead_s = 0.01;        // where the PD part of the command is set
  double torque_margin = 0.9;        // torques limited to this share of the effort limit
  // Recovery steps: when the capture point leaves the feet by step_trigger_m, one foot steps to
  // where it will be at touchdown (plus an overshoot), within the leg's reach.
  bool recovery_steps = true;
  double step_trigger_m = 0.02, step_duration_s = 0.35, step_height_m = 0.05, step_overshoot_m = 0.04;
  double max_step_m = 0.3, min_step_width_m = 0.18, max_step_width_m = 0.45, touchdown_depth_m = 0.003;
  double swing_kp = 400.0, swing_kd = 40.0, swing_weight = 10.0, swing_leg_weight = 0.05;
  double step_rest_s = 0.3;          // double support after a touchdown before another step
};

struct TsidDiagnostics {
  Eigen::Vector3d com = Eigen::Vector3d::Zero();         // relative to the feet's midpoint
  Eigen::Vector3d com_target = Eigen::Vector3d::Zero();  // after the support clamp
  Eigen::Vector3d com_reference = Eigen::Vector3d::Zero();
  double com_clamp_m = 0;        // how far the reference CoM was moved to stay over the feet
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();  // the centre of pressure the balance law asks for
  Eigen::VectorXd tau;           // joint torques of the solution (hardware order)
  Eigen::VectorXd forces;        // contact forces, 8 x 3, left foot first
  bool stepping = false;         // a recovery step is in progress
  long steps = 0;                // recovery steps taken since reset
  int qp_iterations = 0;
  long qp_failures = 0;          // ticks whose QP failed (the previous command was kept)
  double solve_us = 0;           // this tick's QP time
};

class TsidController : public Controller {
 public:
  // Builds MuJoCo's copy of `model` (lib/sim's MJCF writer). Throws std::invalid_argument when
  // the model lacks the G1's feet or pelvis.
  TsidController(const robot::RobotModel& model, const JointGains& gains, TsidOptions options = {});
  ~TsidController() override;

  std::string name() const override { return "tsid"; }
  robot::MotorCommand command(const robot::LowState& state, const QueueOutput& refs,
                              const JointGains& gains) override;
  void reset() override;

  const TsidDiagnostics& diagnostics() const { return diag_; }
  const TsidOptions& options() const { return options_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TsidOptions options_;
  TsidDiagnostics diag_;
};

}  // namespace sh::control
