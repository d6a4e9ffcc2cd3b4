// GMR's differential IK (robot-side.md 1.5), one frame at a time, warm-started.
//
// Each solve minimises, over the tangent step dq (nv = 6 + nq: base linear world, base angular
// in the base frame, joints, as sh::robot's Jacobians),
//     sum_t |W_t (e_t - A_t dq)|^2 + (sum_t mu_t + damping) |dq|^2,   mu_t = lm |W_t e_t|^2,
// with W_t = diag(pos_w x3, rot_w x3) (so the weights enter squared), e_t = [p* - p ;
// log(R* R^T)] in the world frame, A_t = [Jp ; Jr^-1(e_r) Jw] (Jr^-1: the inverse right
// Jacobian of SO(3), so the rotation error is linearised exactly as mink's jlog does), and
// the box  gain (q_lo - q) <= dq_joint <= gain (q_hi - q); the base is free. Then q += dq.
// A matched robot body the model lacks may be a config robot_frames point on another body
// (the G1 toe points on the official files). Per stage: solve once, then again while the unweighted error norm (all 6 components of all
// tasks) drops by more than stop_tolerance, at most max_extra_solves more times; stage 1 then
// stage 2 on the same configuration.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/retarget/box_qp.h"
#include "sh/retarget/config.h"
#include "sh/retarget/human.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"

namespace sh::retarget {

struct RobotPose {
  Eigen::Vector3d base_pos = Eigen::Vector3d::Zero();
  Quat base_quat = Quat(1, 0, 0, 0);  // w x y z
  Eigen::VectorXd q;                  // nq joint angles, motor (hardware) order
};

struct IkFrameStats {
  int solves = 0;                     // QP solves (both stages)
  std::vector<double> pos_error;      // per match entry: |p* - p| [m] after the frame
  std::vector<double> rot_error;      // per match entry: angle of R* R^T [rad]
};

class IkSolver {
 public:
  IkSolver(const robot::RobotModel& model, const RetargetConfig& config);

  // Solves one frame starting from *pose (the previous frame's solution). On the first frame
  // call initial_pose() first.
  void solve(const TargetFrame& targets, RobotPose* pose, IkFrameStats* stats);
  // The nominal start: joints zero (or GMR's robot_initial_qpos), base at the model's initial
  // pose, or at the root target (position and orientation) if first_frame_base is "target".
  RobotPose initial_pose(const TargetFrame& first_targets) const;

  // Effective IK limits (model limits intersected with the config's ik_joint_limits).
  const Eigen::VectorXd& lower() const { return lo_q_; }
  const Eigen::VectorXd& upper() const { return hi_q_; }
  const std::vector<int>& task_bodies() const { return body_; }
  const std::vector<Eigen::Vector3d>& task_offsets() const { return offset_; }
  const robot::RobotModel& model() const { return model_; }
  const robot::RobotData& data() const { return data_; }

 private:
  void evaluate(const TargetFrame& t, const RobotPose& pose);  // FK and errors
  void linearise();                                             // A_ at the current FK
  double error_norm() const;
  void step(int stage, RobotPose* pose);

  const robot::RobotModel& model_;
  IkSettings s_;
  int nq_, nv_, nt_;
  int root_task_ = 0;
  std::vector<int> body_;
  std::vector<Eigen::Vector3d> offset_;  // task point in the body frame (zero: the origin)
  std::vector<std::array<double, 2>> wp_, wr_;
  Eigen::VectorXd lo_q_, hi_q_, q0_;
  robot::RobotData data_;
  // Scratch (sized once).
  Eigen::MatrixXd J_;       // 6 x nv, one body
  Eigen::MatrixXd A_;       // 6 nt x nv: the linearised task rows (unweighted)
  Eigen::VectorXd e_;       // 6 nt: errors
  Eigen::MatrixXd WA_;      // weighted rows for the current stage
  Eigen::VectorXd We_;
  Eigen::MatrixXd H_;
  Eigen::VectorXd g_, lo_, hi_, dq_;
  BoxQp qp_;
};

}  // namespace sh::retarget
