// Rotations between axis-angle, matrix, quaternion (w, x, y, z) and 6D.
//
// Matrices act on column vectors (v' = R v). The 6D form is the first two ROWS of R,
// [R00 R01 R02 R10 R11 R12] (PyTorch3D's matrix_to_rotation_6d, as GestureLSM/EMAGE use it);
// decoding is Gram-Schmidt on those rows. All conversions are exact to rounding near angle 0
// (Taylor terms) and near pi (the axis is taken from the symmetric part of R).
#pragma once

#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/motion/types.h"

namespace sh::motion {

Eigen::Matrix3d axis_angle_to_matrix(const Eigen::Vector3d& aa);
Eigen::Vector3d matrix_to_axis_angle(const Eigen::Matrix3d& R);  // angle in [0, pi]
Quat matrix_to_quat(const Eigen::Matrix3d& R);                   // w >= 0
Eigen::Matrix3d quat_to_matrix(const Quat& q);                   // q need not be unit
Quat axis_angle_to_quat(const Eigen::Vector3d& aa);
Eigen::Vector3d quat_to_axis_angle(const Quat& q);
Vector6d matrix_to_6d(const Eigen::Matrix3d& R);
Eigen::Matrix3d sixd_to_matrix(const Vector6d& d);
// Shortest-arc spherical interpolation, t in [0, 1].
Quat quat_slerp(const Quat& a, const Quat& b, double t);

// Batched forms over rows: each row holds J rotations side by side
// (N x 3J axis-angle, N x 6J 6D, N x 4J quaternions, N x 9J row-major matrices).
RowMatrixXd axis_angle_to_6d(const RowMatrixXd& aa);
RowMatrixXd sixd_to_axis_angle(const RowMatrixXd& d6);
RowMatrixXd axis_angle_to_quat(const RowMatrixXd& aa);
RowMatrixXd quat_to_axis_angle(const RowMatrixXd& q);
RowMatrixXd axis_angle_to_matrix(const RowMatrixXd& aa);
RowMatrixXd sixd_to_matrix(const RowMatrixXd& d6);

// A fixed-size expression (0.5 * aa, m.block<1, 3>(r, c), ...) converts to both the single
// and the batched argument types, which C++ calls ambiguous; these route it to the single
// form. Dynamic-size blocks stay ambiguous on purpose: say which one you mean.
template <typename D, typename = std::enable_if_t<D::SizeAtCompileTime == 3>>
Eigen::Matrix3d axis_angle_to_matrix(const Eigen::MatrixBase<D>& aa) {
  return axis_angle_to_matrix(Eigen::Vector3d(aa));
}
template <typename D, typename = std::enable_if_t<D::SizeAtCompileTime == 3>>
Quat axis_angle_to_quat(const Eigen::MatrixBase<D>& aa) {
  return axis_angle_to_quat(Eigen::Vector3d(aa));
}
template <typename D, typename = std::enable_if_t<D::SizeAtCompileTime == 4>>
Eigen::Vector3d quat_to_axis_angle(const Eigen::MatrixBase<D>& q) {
  return quat_to_axis_angle(Quat(q));
}
template <typename D, typename = std::enable_if_t<D::SizeAtCompileTime == 6>>
Eigen::Matrix3d sixd_to_matrix(const Eigen::MatrixBase<D>& d) {
  return sixd_to_matrix(Vector6d(d));
}

}  // namespace sh::motion
