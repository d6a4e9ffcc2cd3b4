// Forward kinematics and linear blend skinning as free functions over (model, inputs, state).
//
// 1. shape: v_shaped = v_template + S betas + E expressions; joints J = J_regressor v_shaped
//    (for the skeleton alone: rest_joints + joint_shapedirs betas, the same numbers).
// 2. pose: R_j = Rodrigues(theta_j), with the mean hand added unless model.flat_hand_mean.
// 3. FK: G_0 = [R_0 | J_0], G_i = G_parent [R_i | J_i - J_parent]; posed joint i = G_i.t + trans.
// 4. LBS: v_posed = v_shaped + P vec(R_j - I)_{j>=1}; v' = sum_i w_i G_i [I | -J_i] v_posed + trans.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/body/model.h"

namespace sh::body {

struct BodyState {
  RowMatrixXd rest_joints;                                  // 55 x 3, shaped
  RowMatrixXd joints;                                       // 55 x 3, posed (+ trans)
  std::array<Eigen::Matrix3d, motion::kNumJoints> global_rot;
  std::array<Eigen::Isometry3d, motion::kNumJoints> global;  // G_i (without trans)
  RowMatrixXd vertices;                                     // V x 3 after skinning, if asked
};

// betas/expressions may be shorter than the model's (the rest are zero) or empty; values past
// the model's count are ignored (e.g. BEAT2's 300 betas on the 2-beta stand-in).
// pose: 165 axis-angle values. Fills rest_joints, joints, global_rot, global.
void forward_kinematics(const BodyModel& model, const Eigen::VectorXd& betas,
                        const Eigen::VectorXd& pose, const Eigen::Vector3d& trans,
                        BodyState* state);

// FK then skinning (needs a mesh). Fills vertices too. Unlike forward_kinematics, the joints
// here include the expressions' (small) effect through J_regressor, as the SMPL-X layer has it.
void skin(const BodyModel& model, const Eigen::VectorXd& betas, const Eigen::VectorXd& expressions,
          const Eigen::VectorXd& pose, const Eigen::Vector3d& trans, BodyState* state);

// Shaped template vertices (V x 3) and shaped rest joints (55 x 3).
RowMatrixXd shaped_vertices(const BodyModel& model, const Eigen::VectorXd& betas,
                            const Eigen::VectorXd& expressions);
RowMatrixXd shaped_joints(const BodyModel& model, const Eigen::VectorXd& betas);

// Joint positions for a whole clip: poses T x 165, trans T x 3 -> T x 165 (55 joints x xyz).
RowMatrixXd joint_positions(const BodyModel& model, const Eigen::VectorXd& betas,
                            const RowMatrixXd& poses, const RowMatrixXd& trans);

}  // namespace sh::body
