// The robot's rigid-body dynamics for the whole-body tracker (private to lib/control): MuJoCo's
// copy of the robot model, the floating-base state estimated from a LowState, and at that state
// the mass matrix, the bias forces and the Jacobians the tracker's QP is made of.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sh/robot/g1.h"
#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

struct mjModel_;
struct mjData_;

namespace sh::control {

// The G1's contact points and sole centre (sh/robot/g1.h): four per foot, left foot first.
inline constexpr int kPointsPerFoot = robot::kG1FootContactsPerFoot;
inline constexpr int kFootPoints = 2 * kPointsPerFoot;

struct TsidDynamics {
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  // Throws std::invalid_argument when the model lacks a floating base or the G1's feet.
  explicit TsidDynamics(const robot::RobotModel& model);
  ~TsidDynamics();
  TsidDynamics(const TsidDynamics&) = delete;
  TsidDynamics& operator=(const TsidDynamics&) = delete;

  // Base position and velocity from the planted feet (planted[i]: soles on the floor, their
  // midpoint at the origin, their mean velocity zero), orientation and angular velocity from the
  // IMU; then the dynamics and every Jacobian at that state.
  void evaluate(const robot::LowState& s, const bool planted[2]);

  Eigen::Matrix3d body_rot(int b) const;
  Eigen::Vector3d point(int b, const Eigen::Vector3d& local) const;
  Eigen::Vector3d com() const;

  mjModel_* m = nullptr;
  mjData_* d = nullptr;
  int n = 0, nv = 0;
  std::vector<int> dof, qadr;  // per hardware joint: MuJoCo dof and qpos address
  int foot[2] = {-1, -1}, pelvis = -1;
  Eigen::VectorXd effort;      // per joint [N m]
  double total_mass = 0;
  // At the estimated state.
  Eigen::VectorXd qpos, qvel, h;               // h: bias forces plus passive damping
  Eigen::MatrixXd M, Jc, Jfoot, Jcom, Jpel;    // Jc: the 8 contact points; Jfoot: 6 rows per foot
  Eigen::VectorXd dJv_foot, dJv_com, dJv_pel;  // J-dot times v

 private:
  void set_state(const Eigen::VectorXd& pos);
  void point_jacobian(int b, const Eigen::Vector3d& local, Eigen::MatrixXd& J, int r, bool rotation);
  void task_jacobians();
  RowMatrix jp, jr;
};

}  // namespace sh::control
