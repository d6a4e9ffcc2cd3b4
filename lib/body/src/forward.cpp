// Forward kinematics and linear blend skinning (body-data-mocap.md 1.4).
//
// Every path here runs kinematics.h's pose_joint_frames, the code that fitting differentiates.
// The skeleton path (forward_kinematics, joint_positions) never touches the mesh: shaped
// joints come from rest_joints + joint_shapedirs * betas, which is J_regressor * v_shaped
// without forming v_shaped. joint_positions runs a clip with fixed-size scratch on the
// stack, so its cost is 55 small rotations per frame and no allocation per frame.
#include "sh/body/forward.h"

#include <stdexcept>
#include <string>

#include "sh/body/kinematics.h"

namespace sh::body {
namespace {

constexpr int kJ = motion::kNumJoints;

void require_pose(const Eigen::VectorXd& pose) {
  if (pose.size() != motion::kPoseDims) {
    throw std::invalid_argument("body pose: expected " + std::to_string(motion::kPoseDims) +
                                " axis-angle values, got " + std::to_string(pose.size()));
  }
}

// Shaped rest joints, written into `out` (55 x 3); betas beyond the model's are ignored.
void shaped_joints_into(const BodyModel& model, const Eigen::VectorXd& betas, RowMatrixXd* out) {
  *out = model.rest_joints;
  const int n = std::min<int>(static_cast<int>(betas.size()), model.num_betas());
  if (n == 0) return;
  const Eigen::VectorXd d = model.joint_shapedirs.leftCols(n) * betas.head(n);
  for (int j = 0; j < kJ; ++j) {
    for (int c = 0; c < 3; ++c) (*out)(j, c) += d(3 * j + c);
  }
}

// FK over given shaped joints J (55 x 3), through kinematics.h's one code path. Fills global,
// global_rot and joints; `local` gets the local rotations (the pose feature of the blend
// shapes needs them), `a` the translations of the rest-removed transforms (skinning).
struct FkScratch {
  std::array<Eigen::Matrix3d, kJ> local;
  std::array<Eigen::Vector3d, kJ> a;
};

Eigen::Matrix3d matrix_from_row_major(const double* m) {
  Eigen::Matrix3d R;
  R << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return R;
}

void fk_from_joints(const BodyModel& model, const RowMatrixXd& J, const Eigen::VectorXd& pose,
                    const Eigen::Vector3d& trans, BodyState* state, FkScratch* s) {
  double rot[9 * kJ], pos[3 * kJ], local[9 * kJ];
  pose_joint_frames(model, J.data(), pose.data(), kJ, rot, pos, local);
  state->joints.resize(kJ, 3);
  for (int j = 0; j < kJ; ++j) {
    const Eigen::Matrix3d Rg = matrix_from_row_major(rot + 9 * j);
    const Eigen::Vector3d x(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2]);
    s->local[j] = matrix_from_row_major(local + 9 * j);
    s->a[j] = x - Rg * J.row(j).transpose();
    state->global_rot[j] = Rg;
    Eigen::Isometry3d& G = state->global[j];
    G.setIdentity();
    G.linear() = Rg;
    G.translation() = x;
    for (int c = 0; c < 3; ++c) state->joints(j, c) = x(c) + trans(c);
  }
}

}  // namespace

RowMatrixXd shaped_joints(const BodyModel& model, const Eigen::VectorXd& betas) {
  RowMatrixXd J;
  shaped_joints_into(model, betas, &J);
  return J;
}

RowMatrixXd shaped_vertices(const BodyModel& model, const Eigen::VectorXd& betas,
                            const Eigen::VectorXd& expressions) {
  RowMatrixXd v = model.v_template;
  const int V = model.num_vertices();
  Eigen::VectorXd offset = Eigen::VectorXd::Zero(3 * V);
  bool any = false;
  const int nb = std::min<int>(static_cast<int>(betas.size()), model.num_betas());
  if (nb > 0 && V > 0) {
    offset += model.shapedirs.leftCols(nb) * betas.head(nb);
    any = true;
  }
  const int ne = std::min<int>(static_cast<int>(expressions.size()), model.num_expressions());
  if (ne > 0 && V > 0) {
    offset += model.exprdirs.leftCols(ne) * expressions.head(ne);
    any = true;
  }
  if (any) v += Eigen::Map<const RowMatrixXd>(offset.data(), V, 3);
  return v;
}

void forward_kinematics(const BodyModel& model, const Eigen::VectorXd& betas,
                        const Eigen::VectorXd& pose, const Eigen::Vector3d& trans,
                        BodyState* state) {
  require_pose(pose);
  shaped_joints_into(model, betas, &state->rest_joints);
  FkScratch scratch;
  fk_from_joints(model, state->rest_joints, pose, trans, state, &scratch);
}

void skin(const BodyModel& model, const Eigen::VectorXd& betas, const Eigen::VectorXd& expressions,
          const Eigen::VectorXd& pose, const Eigen::Vector3d& trans, BodyState* state) {
  require_pose(pose);
  if (!model.has_mesh()) {
    throw std::invalid_argument("body skin: model '" + model.name + "' has no mesh");
  }
  const int V = model.num_vertices();
  const RowMatrixXd v_shaped = shaped_vertices(model, betas, expressions);

  // Joints are regressed from v_shaped before the pose correctives. The beta part is
  // precomputed (joint_shapedirs); expressions move the face and so, slightly, the
  // head/jaw/eye joints: that part is regressed here.
  shaped_joints_into(model, betas, &state->rest_joints);
  const int ne = std::min<int>(static_cast<int>(expressions.size()), model.num_expressions());
  if (ne > 0) {
    const Eigen::VectorXd e = model.exprdirs.leftCols(ne) * expressions.head(ne);
    state->rest_joints += model.j_regressor * Eigen::Map<const RowMatrixXd>(e.data(), V, 3);
  }

  FkScratch scratch;
  fk_from_joints(model, state->rest_joints, pose, trans, state, &scratch);

  // Pose blend shapes: feature vec(R_j - I), row-major, joints 1..54 (the root excluded).
  RowMatrixXd v_posed = v_shaped;
  if (model.posedirs.cols() > 0) {
    Eigen::VectorXd feature(9 * (kJ - 1));
    for (int j = 1; j < kJ; ++j) {
      const Eigen::Matrix3d D = scratch.local[j] - Eigen::Matrix3d::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) feature(9 * (j - 1) + 3 * r + c) = D(r, c);
      }
    }
    const Eigen::VectorXd offset = model.posedirs * feature;
    v_posed += Eigen::Map<const RowMatrixXd>(offset.data(), V, 3);
  }

  // A_i = G_i [I | -J_i]: the rest pose removed, so A_i maps rest-space points.
  std::array<Eigen::Matrix<double, 3, 4>, kJ> A;
  for (int j = 0; j < kJ; ++j) {
    A[j].leftCols<3>() = state->global_rot[j];
    A[j].col(3) = scratch.a[j];
  }

  state->vertices.resize(V, 3);
  for (int v = 0; v < V; ++v) {
    Eigen::Matrix<double, 3, 4> T = Eigen::Matrix<double, 3, 4>::Zero();
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(model.weights, v); it;
         ++it) {
      T += it.value() * A[it.col()];
    }
    const Eigen::Vector3d p(v_posed(v, 0), v_posed(v, 1), v_posed(v, 2));
    const Eigen::Vector3d q = T.leftCols<3>() * p + T.col(3) + trans;
    for (int c = 0; c < 3; ++c) state->vertices(v, c) = q(c);
  }
}

RowMatrixXd joint_positions(const BodyModel& model, const Eigen::VectorXd& betas,
                            const RowMatrixXd& poses, const RowMatrixXd& trans) {
  if (poses.cols() != motion::kPoseDims) {
    throw std::invalid_argument("body joint_positions: poses need " +
                                std::to_string(motion::kPoseDims) + " columns, got " +
                                std::to_string(poses.cols()));
  }
  const Eigen::Index T = poses.rows();
  if (trans.size() != 0 && (trans.rows() != T || trans.cols() != 3)) {
    throw std::invalid_argument("body joint_positions: trans must be " + std::to_string(T) +
                                " x 3 (or empty), got " + std::to_string(trans.rows()) + " x " +
                                std::to_string(trans.cols()));
  }
  const RowMatrixXd J = shaped_joints(model, betas);  // once for the clip

  // kinematics.h's recursion on stack arrays: no allocation per frame.
  RowMatrixXd out(T, motion::kPoseDims);
  double rot[9 * kJ], pos[3 * kJ];
  for (Eigen::Index t = 0; t < T; ++t) {
    pose_joint_frames(model, J.data(), poses.row(t).data(), kJ, rot, pos);
    const Eigen::Vector3d tr =
        trans.size() != 0 ? Eigen::Vector3d(trans.row(t).transpose()) : Eigen::Vector3d::Zero();
    for (int j = 0; j < kJ; ++j) {
      for (int c = 0; c < 3; ++c) out(t, 3 * j + c) = pos[3 * j + c] + tr(c);
    }
  }
  return out;
}

}  // namespace sh::body
