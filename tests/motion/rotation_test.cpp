#include "sh/motion/rotation.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "motion_test_util.h"

namespace sh::motion {
namespace {

using test::kPi;

// Axes for the edge-angle tests: the coordinate axes (both signs), a diagonal, and randoms.
std::vector<Eigen::Vector3d> test_axes() {
  std::vector<Eigen::Vector3d> axes = {
      Eigen::Vector3d::UnitX(),  Eigen::Vector3d::UnitY(),  Eigen::Vector3d::UnitZ(),
      -Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ(),
      Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(-1, 2, -3).normalized()};
  std::mt19937_64 rng(7);
  for (int i = 0; i < 8; ++i) axes.push_back(test::random_axis(rng));
  return axes;
}

TEST(MotionRotation, MatrixMatchesEigenAndIsOrthonormal) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d aa = test::random_axis_angle(rng, 2.0 * kPi);
    const Eigen::Matrix3d R = axis_angle_to_matrix(aa);
    EXPECT_LT((R - test::eigen_matrix(aa)).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT(test::orthonormality_error(R), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(MotionRotation, RandomRoundTrips) {
  std::mt19937_64 rng(2);
  double worst_aa = 0, worst_q = 0, worst_6d = 0;
  for (int i = 0; i < 5000; ++i) {
    // Angles in [0, pi - 1e-3): the axis-angle is then unique, so it must come back as is.
    const Eigen::Vector3d aa = test::random_axis_angle(rng, kPi - 1e-3);
    const Eigen::Matrix3d R = axis_angle_to_matrix(aa);
    worst_aa = std::max(worst_aa, (matrix_to_axis_angle(R) - aa).norm());
    const Quat q = axis_angle_to_quat(aa);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_GE(q(0), 0.0);
    worst_q = std::max(worst_q, (quat_to_axis_angle(q) - aa).norm());
    EXPECT_LT((quat_to_matrix(q) - R).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((matrix_to_quat(R) - q).norm(), 1e-14);
    worst_6d = std::max(worst_6d, (sixd_to_matrix(matrix_to_6d(R)) - R).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_aa, 1e-12);
  EXPECT_LT(worst_q, 1e-13);
  EXPECT_LT(worst_6d, 1e-14);
}

TEST(MotionRotation, EdgeAnglesRoundTrip) {
  for (double angle : {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, 1.0, kPi - 1e-4, kPi - 1e-7}) {
    for (const Eigen::Vector3d& n : test_axes()) {
      const Eigen::Vector3d aa = angle * n;
      const Eigen::Matrix3d R = axis_angle_to_matrix(aa);
      EXPECT_LT((R - test::eigen_matrix(aa)).cwiseAbs().maxCoeff(), 1e-15) << angle;
      EXPECT_LT(test::orthonormality_error(R), 4e-15) << angle;
      // Relative accuracy for small angles (1e-9 must not come back as 0 or 1.0000001e-9),
      // absolute near pi.
      const double tol = 1e-13 * std::max(angle, 1e-3);
      EXPECT_LT((matrix_to_axis_angle(R) - aa).norm(), tol) << "angle " << angle;
      EXPECT_LT((quat_to_axis_angle(axis_angle_to_quat(aa)) - aa).norm(), tol) << angle;
      EXPECT_LT((quat_to_axis_angle(matrix_to_quat(R)) - aa).norm(), tol) << angle;
    }
  }
}

TEST(MotionRotation, ExactlyPi) {
  for (const Eigen::Vector3d& n : test_axes()) {
    const Eigen::Vector3d aa = kPi * n;
    const Eigen::Matrix3d R = axis_angle_to_matrix(aa);
    // Both +n pi and -n pi are the same rotation; either is a correct answer.
    const Eigen::Vector3d back = matrix_to_axis_angle(R);
    EXPECT_NEAR(back.norm(), kPi, 1e-12);
    EXPECT_LT(std::min((back - aa).norm(), (back + aa).norm()), 1e-12) << n.transpose();
    EXPECT_LT((axis_angle_to_matrix(back) - R).cwiseAbs().maxCoeff(), 1e-14);

    // The same through the exact symmetric matrix 2 n n^T - I (antisymmetric part exactly 0).
    const Eigen::Matrix3d S = 2.0 * n * n.transpose() - Eigen::Matrix3d::Identity();
    const Eigen::Vector3d s = matrix_to_axis_angle(S);
    EXPECT_NEAR(s.norm(), kPi, 1e-12);
    EXPECT_NEAR(std::abs(s.normalized().dot(n)), 1.0, 1e-14);
    const Quat q = matrix_to_quat(S);
    EXPECT_NEAR(q(0), 0.0, 1e-15);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  }
}

TEST(MotionRotation, AnglesAbovePiWrap) {
  // 1.5 pi about n is 0.5 pi about -n: the quaternion is canonicalised to w >= 0 and the
  // axis-angle comes back in [0, pi].
  const Eigen::Vector3d n = Eigen::Vector3d(1, -2, 0.5).normalized();
  const Quat q = axis_angle_to_quat(1.5 * kPi * n);
  EXPECT_GE(q(0), 0.0);
  EXPECT_LT((quat_to_axis_angle(q) - (-0.5 * kPi) * n).norm(), 1e-14);
  EXPECT_LT((matrix_to_axis_angle(axis_angle_to_matrix(1.5 * kPi * n)) + 0.5 * kPi * n).norm(),
            1e-14);
  EXPECT_LT((quat_to_matrix(q) - test::eigen_matrix(1.5 * kPi * n)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(MotionRotation, QuatSignAndScaleInvariance) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d aa = test::random_axis_angle(rng, kPi - 1e-3);
    const Quat q = axis_angle_to_quat(aa);
    const Eigen::Matrix3d R = quat_to_matrix(q);
    EXPECT_LT((quat_to_matrix(Quat(-q)) - R).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((quat_to_matrix(Quat(3.7 * q)) - R).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((quat_to_axis_angle(Quat(-2.0 * q)) - aa).norm(), 1e-13);
  }
  EXPECT_EQ(quat_to_axis_angle(Quat(1, 0, 0, 0)), Eigen::Vector3d::Zero());
  EXPECT_EQ(quat_to_matrix(Quat(0, 0, 0, 0)), Eigen::Matrix3d::Identity());
}

TEST(MotionRotation, SixDIsFirstTwoRows) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d R = axis_angle_to_matrix(test::random_axis_angle(rng));
    const Vector6d d = matrix_to_6d(R);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(d(k), R(0, k));
      EXPECT_EQ(d(3 + k), R(1, k));
    }
  }
  // A known matrix: 90 degrees about z maps x to y, so R = [[0,-1,0],[1,0,0],[0,0,1]].
  // Rows give (0,-1,0, 1,0,0); Zhou et al.'s columns would give (0,1,0, -1,0,0).
  const Vector6d d = matrix_to_6d(axis_angle_to_matrix(Eigen::Vector3d(0, 0, kPi / 2)));
  Vector6d expect;
  expect << 0, -1, 0, 1, 0, 0;
  EXPECT_LT((d - expect).cwiseAbs().maxCoeff(), 1e-15);
  // Small rotation about z by a: (cos a, -sin a, 0, sin a, cos a, 0).
  const double a = 0.2;
  const Vector6d e = matrix_to_6d(axis_angle_to_matrix(Eigen::Vector3d(0, 0, a)));
  expect << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0;
  EXPECT_LT((e - expect).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(MotionRotation, GestureLsmRootNearIdentity) {
  // GestureLSM's shipped mean for the root 6D is close to (1,0,0,0,1,0) (mostly upright
  // root orientations): any near-identity root must encode close to that.
  std::mt19937_64 rng(5);
  Vector6d identity;
  identity << 1, 0, 0, 0, 1, 0;
  EXPECT_EQ(matrix_to_6d(Eigen::Matrix3d::Identity()), identity);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d aa = 0.05 * test::random_axis(rng);
    const Vector6d d = matrix_to_6d(axis_angle_to_matrix(aa));
    EXPECT_LT((d - identity).cwiseAbs().maxCoeff(), 0.051);
    EXPECT_GT((d - identity).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(MotionRotation, SixDDecodeOfNonOrthogonalInput) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Vector6d d;
    for (int k = 0; k < 6; ++k) d(k) = 2.0 * g(rng);
    const Eigen::Matrix3d R = sixd_to_matrix(d);
    EXPECT_LT(test::orthonormality_error(R), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    const Eigen::Vector3d a1 = d.head<3>(), a2 = d.tail<3>();
    // Row 0 points along a1; row 1 lies in the plane of a1, a2 on a2's side.
    EXPECT_LT((R.row(0).transpose() - a1.normalized()).norm(), 1e-14);
    EXPECT_NEAR(R.row(1).dot(a1.cross(a2)), 0.0, 1e-12 * a1.norm() * a2.norm());
    EXPECT_GT(R.row(1).dot(a2), 0.0);
    // Scaling either row changes nothing.
    Vector6d scaled = d;
    scaled.head<3>() *= 5.0;
    scaled.tail<3>() *= 0.1;
    EXPECT_LT((sixd_to_matrix(scaled) - R).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(MotionRotation, SixDDecodeOfDegenerateInputIsARotation) {
  Vector6d zero = Vector6d::Zero();
  Vector6d parallel;
  parallel << 0, 2, 0, 0, -3, 0;
  for (const Vector6d& d : {zero, parallel}) {
    const Eigen::Matrix3d R = sixd_to_matrix(d);
    EXPECT_TRUE(R.allFinite());
    EXPECT_LT(test::orthonormality_error(R), 1e-15);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
  }
  EXPECT_LT((sixd_to_matrix(parallel).row(0) - Eigen::RowVector3d(0, 1, 0)).norm(), 1e-15);
}

TEST(MotionRotation, BatchedFormsEqualSingleOnes) {
  std::mt19937_64 rng(8);
  const int N = 7, J = 5;
  RowMatrixXd aa(N, 3 * J);
  for (int r = 0; r < N; ++r) {
    for (int j = 0; j < J; ++j) aa.block<1, 3>(r, 3 * j) = test::random_axis_angle(rng).transpose();
  }
  const RowMatrixXd d6 = axis_angle_to_6d(aa);
  const RowMatrixXd q = axis_angle_to_quat(aa);
  const RowMatrixXd m = axis_angle_to_matrix(aa);
  const RowMatrixXd m6 = sixd_to_matrix(d6);
  const RowMatrixXd back6 = sixd_to_axis_angle(d6);
  const RowMatrixXd backq = quat_to_axis_angle(q);
  ASSERT_EQ(d6.rows(), N);
  ASSERT_EQ(d6.cols(), 6 * J);
  ASSERT_EQ(q.cols(), 4 * J);
  ASSERT_EQ(m.cols(), 9 * J);
  ASSERT_EQ(m6.cols(), 9 * J);
  ASSERT_EQ(back6.cols(), 3 * J);
  ASSERT_EQ(backq.cols(), 3 * J);
  for (int r = 0; r < N; ++r) {
    for (int j = 0; j < J; ++j) {
      const Eigen::Vector3d v = aa.block<1, 3>(r, 3 * j).transpose();
      const Eigen::Matrix3d R = axis_angle_to_matrix(v);
      EXPECT_EQ(Vector6d(d6.block<1, 6>(r, 6 * j).transpose()), matrix_to_6d(R));
      EXPECT_EQ(Quat(q.block<1, 4>(r, 4 * j).transpose()), axis_angle_to_quat(v));
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          EXPECT_EQ(m(r, 9 * j + 3 * a + b), R(a, b));  // row-major 3x3 per joint
          EXPECT_EQ(m6(r, 9 * j + 3 * a + b), sixd_to_matrix(matrix_to_6d(R))(a, b));
        }
      }
      const Eigen::Vector3d b6 = back6.block<1, 3>(r, 3 * j).transpose();
      const Eigen::Vector3d bq = backq.block<1, 3>(r, 3 * j).transpose();
      EXPECT_EQ(b6, matrix_to_axis_angle(sixd_to_matrix(matrix_to_6d(R))));
      EXPECT_EQ(bq, quat_to_axis_angle(axis_angle_to_quat(v)));
      EXPECT_LT(test::rotation_distance(axis_angle_to_matrix(b6), R), 1e-12);
    }
  }
}

TEST(MotionRotation, BatchedFormsRejectBadWidths) {
  const RowMatrixXd bad(2, 5);
  EXPECT_THROW(axis_angle_to_6d(bad), std::invalid_argument);
  EXPECT_THROW(axis_angle_to_quat(bad), std::invalid_argument);
  EXPECT_THROW(axis_angle_to_matrix(bad), std::invalid_argument);
  EXPECT_THROW(sixd_to_axis_angle(bad), std::invalid_argument);
  EXPECT_THROW(sixd_to_matrix(bad), std::invalid_argument);
  EXPECT_THROW(quat_to_axis_angle(RowMatrixXd(2, 6)), std::invalid_argument);
  try {
    axis_angle_to_6d(bad);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("got 5"), std::string::npos) << e.what();
  }
  // Zero rows are fine.
  EXPECT_EQ(axis_angle_to_6d(RowMatrixXd(0, 165)).cols(), 330);
}

TEST(MotionRotation, SlerpEndpointsAndMidpoint) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d aa = test::random_axis_angle(rng);
    const Eigen::Vector3d bb = test::random_axis_angle(rng);
    const Quat a = axis_angle_to_quat(aa), b = axis_angle_to_quat(bb);
    const Quat q0 = quat_slerp(a, b, 0.0), q1 = quat_slerp(a, b, 1.0);
    EXPECT_LT((q0 - a).norm(), 1e-15);
    EXPECT_LT(std::min((q1 - b).norm(), (q1 + b).norm()), 1e-14);
    // The relative rotation a^-1 b, followed a fraction t of the way: angle t * total.
    const Eigen::Matrix3d Ra = quat_to_matrix(a), Rb = quat_to_matrix(b);
    const double total = test::rotation_distance(Ra, Rb);
    for (double t : {0.25, 0.5, 0.9}) {
      const Quat qt = quat_slerp(a, b, t);
      EXPECT_NEAR(qt.norm(), 1.0, 1e-15);
      const Eigen::Matrix3d Rt = quat_to_matrix(qt);
      EXPECT_NEAR(test::rotation_distance(Ra, Rt), t * total, 1e-12);
      EXPECT_NEAR(test::rotation_distance(Rt, Rb), (1 - t) * total, 1e-12);
    }
  }
  // Identity to 90 degrees about y: the midpoint is 45 degrees about y.
  const Quat mid = quat_slerp(Quat(1, 0, 0, 0), axis_angle_to_quat(Eigen::Vector3d(0, kPi / 2, 0)), 0.5);
  EXPECT_LT((quat_to_axis_angle(mid) - Eigen::Vector3d(0, kPi / 4, 0)).norm(), 1e-15);
}

TEST(MotionRotation, SlerpTakesTheShortestArc) {
  // b = 300 degrees about z (w = cos 150 < 0): the short way is -60 degrees, so the midpoint
  // is -30 degrees about z, not +150.
  Quat b;
  b << std::cos(150.0 * kPi / 180.0), 0, 0, std::sin(150.0 * kPi / 180.0);
  const Quat mid = quat_slerp(Quat(1, 0, 0, 0), b, 0.5);
  EXPECT_LT((quat_to_axis_angle(mid) - Eigen::Vector3d(0, 0, -kPi / 6)).norm(), 1e-14);
  // Negating either end changes nothing (as a rotation).
  std::mt19937_64 rng(10);
  for (int i = 0; i < 50; ++i) {
    const Quat p = axis_angle_to_quat(test::random_axis_angle(rng));
    const Quat r = axis_angle_to_quat(test::random_axis_angle(rng));
    const Eigen::Matrix3d M = quat_to_matrix(quat_slerp(p, r, 0.3));
    EXPECT_LT((quat_to_matrix(quat_slerp(p, Quat(-r), 0.3)) - M).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((quat_to_matrix(quat_slerp(Quat(-p), r, 0.3)) - M).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(MotionRotation, SlerpOfNearlyEqualQuaternions) {
  const Quat a = axis_angle_to_quat(Eigen::Vector3d(0.3, -0.2, 0.1));
  const Quat b = axis_angle_to_quat(Eigen::Vector3d(0.3, -0.2, 0.1 + 1e-11));
  const Quat q = quat_slerp(a, b, 0.5);
  EXPECT_TRUE(q.allFinite());
  EXPECT_LT((quat_to_axis_angle(q) - Eigen::Vector3d(0.3, -0.2, 0.1 + 5e-12)).norm(), 1e-15);
  EXPECT_LT((quat_slerp(a, a, 0.37) - a).norm(), 1e-15);
}

}  // namespace
}  // namespace sh::motion

namespace sh::motion {
namespace {

TEST(MotionRotation, FixedSizeExpressionsPickTheSingleForm) {
  const Eigen::Vector3d v(0.1, 0.2, -0.3);
  EXPECT_EQ(axis_angle_to_matrix(2.0 * v), axis_angle_to_matrix(Eigen::Vector3d(2.0 * v)));
  EXPECT_EQ(axis_angle_to_quat(2.0 * v), axis_angle_to_quat(Eigen::Vector3d(2.0 * v)));
  RowMatrixXd rows(2, 6);
  rows << 0.3, 0.1, 0.0, 0.5, -0.2, 0.7, 1, 0, 0, 0, 1, 0;
  EXPECT_EQ(axis_angle_to_matrix(rows.block<1, 3>(0, 3)), axis_angle_to_matrix(Eigen::Vector3d(0.5, -0.2, 0.7)));
  EXPECT_EQ(sixd_to_matrix(rows.block<1, 6>(1, 0)), Eigen::Matrix3d::Identity());
  const Quat q = axis_angle_to_quat(v);
  EXPECT_EQ(quat_to_axis_angle(1.0 * q), quat_to_axis_angle(q));
}

}  // namespace
}  // namespace sh::motion
