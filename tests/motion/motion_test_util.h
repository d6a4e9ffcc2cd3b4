// Shared helpers of the motion tests: seeded random rotations and rotation distances.
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/motion/types.h"

namespace sh::motion::test {

inline constexpr double kPi = 3.14159265358979323846;

// A unit axis uniform on the sphere.
inline Eigen::Vector3d random_axis(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

// Axis-angle with a uniform random axis and an angle uniform in [0, max_angle).
inline Eigen::Vector3d random_axis_angle(std::mt19937_64& rng, double max_angle = kPi) {
  std::uniform_real_distribution<double> a(0.0, max_angle);
  return a(rng) * random_axis(rng);
}

// An independent reference: Eigen's own angle-axis matrix.
inline Eigen::Matrix3d eigen_matrix(const Eigen::Vector3d& aa) {
  const double t = aa.norm();
  if (t == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(t, aa / t).toRotationMatrix();
}

// The angle of the relative rotation A^T B, in [0, pi].
inline double rotation_distance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d D = A.transpose() * B;
  const Eigen::Vector3d v(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * v.norm(), 0.5 * (D.trace() - 1.0));
}

inline double orthonormality_error(const Eigen::Matrix3d& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

}  // namespace sh::motion::test
