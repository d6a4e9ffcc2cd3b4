// Rotation conversions. Each one is written to stay exact to rounding over the whole range:
// small angles use series for the ratios that would otherwise be 0/0, and the matrix-to-
// quaternion step picks the best-conditioned of Shepperd's four branches, which is what keeps
// angles near pi accurate (the antisymmetric part of R vanishes there; the symmetric part
// still holds the axis).
#include "sh/motion/rotation.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sh::motion {
namespace {

// sin(x) / x, accurate for all x (series below 1e-3: the next term is x^6 / 5040 < 2e-22).
double sinc(double x) {
  const double x2 = x * x;
  if (std::abs(x) < 1e-3) return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
  return std::sin(x) / x;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d K;
  K << 0, -v.z(), v.y(),  //
      v.z(), 0, -v.x(),   //
      -v.y(), v.x(), 0;
  return K;
}

Quat canonical(Quat q) { return q(0) < 0 ? Quat(-q) : q; }

void require_multiple(const RowMatrixXd& m, int width, const char* what) {
  if (m.cols() % width != 0) {
    throw std::invalid_argument(std::string(what) + ": expected a multiple of " +
                                std::to_string(width) + " columns, got " +
                                std::to_string(m.cols()));
  }
}

}  // namespace

Eigen::Matrix3d axis_angle_to_matrix(const Eigen::Vector3d& aa) {
  // Rodrigues with the unnormalised skew matrix K = [aa]x (so K^2 = aa aa^T - t^2 I):
  //   R = I + (sin t / t) K + ((1 - cos t) / t^2) K^2.
  // Both ratios come from the half angle without cancellation near 0:
  //   sin t / t = sinc(t/2) cos(t/2),  (1 - cos t) / t^2 = sinc(t/2)^2 / 2.
  const double t2 = aa.squaredNorm();
  const double half = 0.5 * std::sqrt(t2);
  const double h = sinc(half);
  const double a = h * std::cos(half);
  const double b = 0.5 * h * h;
  Eigen::Matrix3d R = b * (aa * aa.transpose());
  R.diagonal().array() += 1.0 - b * t2;
  R += a * skew(aa);
  return R;
}

Quat matrix_to_quat(const Eigen::Matrix3d& R) {
  // Shepperd: of 4w^2, 4x^2, 4y^2, 4z^2 (= 1 + trace, 1 + 2 R_ii - trace) take the largest,
  // get that component from a square root and the others from off-diagonal sums/differences.
  const double tr = R.trace();
  const double d[4] = {tr, R(0, 0), R(1, 1), R(2, 2)};
  int k = 0;
  for (int i = 1; i < 4; ++i) {
    if (d[i] > d[k]) k = i;
  }
  Quat q;
  if (k == 0) {
    const double r = std::sqrt(std::max(0.0, 1.0 + tr));
    const double s = 0.5 / r;
    q << 0.5 * r, (R(2, 1) - R(1, 2)) * s, (R(0, 2) - R(2, 0)) * s, (R(1, 0) - R(0, 1)) * s;
  } else {
    const int i = k - 1, j = (i + 1) % 3, l = (i + 2) % 3;
    const double r = std::sqrt(std::max(0.0, 1.0 + R(i, i) - R(j, j) - R(l, l)));
    const double s = 0.5 / r;
    q(0) = (R(l, j) - R(j, l)) * s;
    q(1 + i) = 0.5 * r;
    q(1 + j) = (R(j, i) + R(i, j)) * s;
    q(1 + l) = (R(l, i) + R(i, l)) * s;
  }
  return canonical(q / q.norm());
}

Eigen::Matrix3d quat_to_matrix(const Quat& q) {
  const double n2 = q.squaredNorm();
  // A zero quaternion is no rotation at all; the identity keeps callers finite.
  if (!(n2 > 0.0)) return Eigen::Matrix3d::Identity();
  const double s = 2.0 / n2;
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix3d R;
  R << 1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y),  //
      s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x),    //
      s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y);
  return R;
}

Quat axis_angle_to_quat(const Eigen::Vector3d& aa) {
  const double t = aa.norm();
  Quat q;
  q(0) = std::cos(0.5 * t);
  q.tail<3>() = (0.5 * sinc(0.5 * t)) * aa;  // sin(t/2) / t = sinc(t/2) / 2
  return canonical(q);
}

Eigen::Vector3d quat_to_axis_angle(const Quat& q0) {
  const Quat q = canonical(q0);
  const Eigen::Vector3d v = q.tail<3>();
  const double s = v.norm();
  const double w = q(0);
  // angle = 2 atan2(|v|, w) in [0, pi]; the axis is v / |v|. Both are scale invariant, so q
  // need not be unit. For tiny |v|, atan2(s, w) / s = (1 - s^2 / (3 w^2)) / w.
  double f;
  if (s == 0.0) {
    f = 0.0;  // the identity (or a zero quaternion): no axis to scale
  } else if (s < 1e-6 * w) {
    f = 2.0 / w * (1.0 - s * s / (3.0 * w * w));
  } else {
    f = 2.0 * std::atan2(s, w) / s;
  }
  return f * v;
}

Eigen::Vector3d matrix_to_axis_angle(const Eigen::Matrix3d& R) {
  return quat_to_axis_angle(matrix_to_quat(R));
}

Vector6d matrix_to_6d(const Eigen::Matrix3d& R) {
  Vector6d d;
  d << R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2);
  return d;
}

Eigen::Matrix3d sixd_to_matrix(const Vector6d& d) {
  // Gram-Schmidt on the two rows. Degenerate input (a zero first row, or a second row
  // parallel to it) still gives a rotation: the missing direction is completed arbitrarily.
  Eigen::Vector3d a1 = d.head<3>(), a2 = d.tail<3>();
  const double n1 = a1.norm();
  Eigen::Vector3d b1 = n1 > 1e-12 ? Eigen::Vector3d(a1 / n1) : Eigen::Vector3d::UnitX();
  Eigen::Vector3d u = a2 - b1.dot(a2) * b1;
  double n2 = u.norm();
  if (!(n2 > 1e-12 * std::max(1.0, a2.norm()))) {
    // Any unit vector perpendicular to b1: cross with the axis b1 is least aligned with.
    Eigen::Index i;
    b1.cwiseAbs().minCoeff(&i);
    u = b1.cross(Eigen::Vector3d::Unit(i));
    n2 = u.norm();
  }
  const Eigen::Vector3d b2 = u / n2;
  const Eigen::Vector3d b3 = b1.cross(b2);
  Eigen::Matrix3d R;
  R.row(0) = b1.transpose();
  R.row(1) = b2.transpose();
  R.row(2) = b3.transpose();
  return R;
}

Quat quat_slerp(const Quat& a0, const Quat& b0, double t) {
  const Quat a = a0.normalized();
  Quat b = b0.normalized();
  if (a.dot(b) < 0) b = -b;  // shortest arc: q and -q are the same rotation
  // The angle between the unit 4-vectors, from atan2 (acos loses half the digits near 0).
  const double omega = 2.0 * std::atan2((a - b).norm(), (a + b).norm());
  // sin(k w) / sin(w) = k sinc(k w) / sinc(w): exact for every omega including 0.
  const double sw = sinc(omega);
  const double ca = (1.0 - t) * sinc((1.0 - t) * omega) / sw;
  const double cb = t * sinc(t * omega) / sw;
  const Quat q = ca * a + cb * b;
  return q / q.norm();
}

// ---- batched forms ----

RowMatrixXd axis_angle_to_6d(const RowMatrixXd& aa) {
  require_multiple(aa, 3, "axis_angle_to_6d");
  const Eigen::Index J = aa.cols() / 3;
  RowMatrixXd out(aa.rows(), 6 * J);
  for (Eigen::Index r = 0; r < aa.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Eigen::Vector3d v = aa.block<1, 3>(r, 3 * j).transpose();
      out.block<1, 6>(r, 6 * j) = matrix_to_6d(axis_angle_to_matrix(v)).transpose();
    }
  }
  return out;
}

RowMatrixXd sixd_to_axis_angle(const RowMatrixXd& d6) {
  require_multiple(d6, 6, "sixd_to_axis_angle");
  const Eigen::Index J = d6.cols() / 6;
  RowMatrixXd out(d6.rows(), 3 * J);
  for (Eigen::Index r = 0; r < d6.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Vector6d d = d6.block<1, 6>(r, 6 * j).transpose();
      out.block<1, 3>(r, 3 * j) = matrix_to_axis_angle(sixd_to_matrix(d)).transpose();
    }
  }
  return out;
}

RowMatrixXd axis_angle_to_quat(const RowMatrixXd& aa) {
  require_multiple(aa, 3, "axis_angle_to_quat");
  const Eigen::Index J = aa.cols() / 3;
  RowMatrixXd out(aa.rows(), 4 * J);
  for (Eigen::Index r = 0; r < aa.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Eigen::Vector3d v = aa.block<1, 3>(r, 3 * j).transpose();
      out.block<1, 4>(r, 4 * j) = axis_angle_to_quat(v).transpose();
    }
  }
  return out;
}

RowMatrixXd quat_to_axis_angle(const RowMatrixXd& q) {
  require_multiple(q, 4, "quat_to_axis_angle");
  const Eigen::Index J = q.cols() / 4;
  RowMatrixXd out(q.rows(), 3 * J);
  for (Eigen::Index r = 0; r < q.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Quat v = q.block<1, 4>(r, 4 * j).transpose();
      out.block<1, 3>(r, 3 * j) = quat_to_axis_angle(v).transpose();
    }
  }
  return out;
}

RowMatrixXd axis_angle_to_matrix(const RowMatrixXd& aa) {
  require_multiple(aa, 3, "axis_angle_to_matrix");
  const Eigen::Index J = aa.cols() / 3;
  RowMatrixXd out(aa.rows(), 9 * J);
  for (Eigen::Index r = 0; r < aa.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Eigen::Vector3d v = aa.block<1, 3>(r, 3 * j).transpose();
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = axis_angle_to_matrix(v);
      out.block<1, 9>(r, 9 * j) = Eigen::Map<const Eigen::Matrix<double, 1, 9>>(R.data());
    }
  }
  return out;
}

RowMatrixXd sixd_to_matrix(const RowMatrixXd& d6) {
  require_multiple(d6, 6, "sixd_to_matrix");
  const Eigen::Index J = d6.cols() / 6;
  RowMatrixXd out(d6.rows(), 9 * J);
  for (Eigen::Index r = 0; r < d6.rows(); ++r) {
    for (Eigen::Index j = 0; j < J; ++j) {
      const Vector6d d = d6.block<1, 6>(r, 6 * j).transpose();
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = sixd_to_matrix(d);
      out.block<1, 9>(r, 9 * j) = Eigen::Map<const Eigen::Matrix<double, 1, 9>>(R.data());
    }
  }
  return out;
}

}  // namespace sh::motion
