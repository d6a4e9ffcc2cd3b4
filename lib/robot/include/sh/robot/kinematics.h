// Forward kinematics and Jacobians as free functions over (model, inputs, data), as MuJoCo's
// mj_kinematics / mj_jacBody / mj_jac and Pinocchio's forwardKinematics / getFrameJacobian.
//
// Velocity / tangent layout (nv = 6 + nq columns), the same as a MuJoCo free joint followed by
// the hinges: [ v_base (3, world frame), w_base (3, base body frame), qdot (nq) ].
// Jacobians are world-aligned like mj_jacBody: rows 0-2 map qvel to the world-frame linear
// velocity of the point, rows 3-5 to the world-frame angular velocity of the body.
// After RobotData is made nothing allocates: call forward_kinematics, then any Jacobian.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sh/robot/model.h"

namespace sh::robot {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

struct RobotData {
  std::vector<Eigen::Vector3d> xpos;     // body origin, world
  std::vector<Quat> xquat;               // body orientation, world (unit, w x y z)
  std::vector<Eigen::Matrix3d> xmat;     // the same as a rotation matrix (body -> world)
  std::vector<Eigen::Vector3d> xaxis;    // per joint: hinge axis, world
  std::vector<Eigen::Vector3d> xanchor;  // per joint: point on the hinge axis, world
  std::vector<Eigen::Vector3d> site_xpos;
  std::vector<Eigen::Matrix3d> site_xmat;
  std::vector<Matrix6Xd> body_jac;       // per body, 6 x nv; filled by body_jacobians()
};

// Data sized for `model` (one per thread).
RobotData make_data(const RobotModel& model);

// FK from the base pose (base_quat need not be unit: it is normalised, as MuJoCo does) and the
// nq joint angles. Throws std::invalid_argument if q has the wrong size.
void forward_kinematics(const RobotModel& model, const Eigen::Vector3d& base_pos,
                        const Quat& base_quat, const Eigen::Ref<const Eigen::VectorXd>& q,
                        RobotData* data);
// The same from a MuJoCo-layout qpos (7 + nq): base position, base quaternion (w x y z), joints.
void forward_kinematics(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& qpos,
                        RobotData* data);

// mj_jac: position (3 x nv) and rotation (3 x nv) Jacobians of a point given in WORLD
// coordinates, moving with `body`. Both outputs must be sized 3 x nv (blocks are fine).
void jacobian(const RobotModel& model, const RobotData& data, int body,
              const Eigen::Vector3d& point_world, Eigen::Ref<Eigen::MatrixXd> jacp,
              Eigen::Ref<Eigen::MatrixXd> jacr);
// 6 x nv [jacp; jacr] of the body origin (mj_jacBody) ...
void body_jacobian(const RobotModel& model, const RobotData& data, int body,
                   Eigen::Ref<Eigen::MatrixXd> J);
// ... of a point fixed to the body, given in the BODY frame (a frame offset, e.g. a toe point) ...
void frame_jacobian(const RobotModel& model, const RobotData& data, int body,
                    const Eigen::Vector3d& offset_in_body, Eigen::Ref<Eigen::MatrixXd> J);
// ... and of a site.
void site_jacobian(const RobotModel& model, const RobotData& data, int site,
                   Eigen::Ref<Eigen::MatrixXd> J);
// All bodies' origin Jacobians into data->body_jac (one pass, shares the chain walk).
void body_jacobians(const RobotModel& model, RobotData* data);

// mj_integratePos: moves (base_pos, base_quat, q) along qvel (nv) for dt. The base rotates by
// exp(w dt) on the right (w in the base frame); base_quat stays unit.
void integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& qvel, double dt,
               Eigen::Vector3d* base_pos, Quat* base_quat, Eigen::VectorXd* q);

// Whole-robot centre of mass in world coordinates (after forward_kinematics).
Eigen::Vector3d center_of_mass(const RobotModel& model, const RobotData& data);

}  // namespace sh::robot
