#include "sh/motion/resample.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "motion_test_util.h"
#include "sh/motion/rotation.h"

namespace sh::motion {
namespace {

using test::kPi;

Eigen::Matrix3d joint_matrix(const RowMatrixXd& aa, int row, int j) {
  return axis_angle_to_matrix(Eigen::Vector3d(aa.block<1, 3>(row, 3 * j).transpose()));
}

// A smooth 3-joint motion: each axis-angle component a slow sinusoid (0.3-1.1 Hz).
RowMatrixXd smooth_motion(int T, double fps) {
  RowMatrixXd aa(T, 9);
  for (int t = 0; t < T; ++t) {
    const double s = t / fps;
    for (int c = 0; c < 9; ++c) {
      const double f = 0.3 + 0.1 * c;
      aa(t, c) = 0.2 * c - 0.8 + 0.6 * std::sin(2 * kPi * f * s + c);
    }
  }
  return aa;
}

TEST(MotionResample, Lengths) {
  EXPECT_EQ(resampled_length(1906, 30, 50), 3176);  // BEAT2 2_scott_0_1_1 to robot rate
  EXPECT_EQ(resampled_length(3176, 50, 30), 1906);
  EXPECT_EQ(resampled_length(1906, 30, 30), 1906);
  EXPECT_EQ(resampled_length(4, 30, 50), 6);   // last input at 0.1 s = output frame 5
  EXPECT_EQ(resampled_length(5, 30, 50), 7);   // last input at 0.1333 s, output 6 at 0.12 s
  EXPECT_EQ(resampled_length(10, 50, 30), 6);  // 0.18 s -> frames at 0, .033, ..., .1667
  // (T - 1) * dst / src rounds to 10.999999999999998 here; the frame must not be lost.
  EXPECT_EQ(resampled_length(12, 29.97, 29.97), 12);
  EXPECT_EQ(resampled_length(12, 29.97, 59.94), 23);
  EXPECT_EQ(resampled_length(1, 30, 50), 1);
  EXPECT_EQ(resampled_length(0, 30, 50), 0);
  // Never past the last input frame, and as many frames as fit.
  for (int T : {2, 3, 17, 128, 1000}) {
    for (double dst : {20.0, 29.97, 50.0, 60.0, 100.0}) {
      const int n = resampled_length(T, 30.0, dst);
      EXPECT_LE((n - 1) / dst, (T - 1) / 30.0 + 1e-9) << T << " " << dst;
      EXPECT_GT(n / dst, (T - 1) / 30.0) << T << " " << dst;
    }
  }
  EXPECT_THROW(resampled_length(10, 0, 50), std::invalid_argument);
  EXPECT_THROW(resampled_length(10, 30, -1), std::invalid_argument);
  EXPECT_THROW(resampled_length(10, 30, std::nan("")), std::invalid_argument);
}

TEST(MotionResample, LinearIsExactOnLinearSignals) {
  const int T = 91;
  RowMatrixXd x(T, 2);
  for (int t = 0; t < T; ++t) x.row(t) << 0.5 + 2.0 * t / 30.0, -1.0 * t / 30.0;
  const RowMatrixXd y = resample_linear(x, 30, 50);
  ASSERT_EQ(y.rows(), resampled_length(T, 30, 50));
  for (int k = 0; k < y.rows(); ++k) {
    EXPECT_NEAR(y(k, 0), 0.5 + 2.0 * k / 50.0, 1e-13);
    EXPECT_NEAR(y(k, 1), -1.0 * k / 50.0, 1e-13);
  }
  EXPECT_EQ(resample_linear(x, 30, 30), x);
  EXPECT_EQ(resample_linear(RowMatrixXd(0, 3), 30, 50).rows(), 0);
}

TEST(MotionResample, IdenticalRotationsStayExact) {
  const Eigen::Vector3d r(0.7, -1.9, 0.4);
  RowMatrixXd aa(60, 6);
  for (int t = 0; t < 60; ++t) aa.row(t) << r.transpose(), 0.0, 0.0, 0.0;
  const RowMatrixXd y = resample_axis_angle(aa, 30, 50);
  ASSERT_EQ(y.rows(), resampled_length(60, 30, 50));
  for (int k = 0; k < y.rows(); ++k) {
    EXPECT_LT((Eigen::Vector3d(y.block<1, 3>(k, 0).transpose()) - r).norm(), 1e-14) << k;
    EXPECT_EQ(y.row(k).tail(3).norm(), 0.0) << k;  // the identity stays exactly the identity
  }
}

TEST(MotionResample, ConstantAngularVelocityIsExact) {
  // Slerp is exact for a uniform rotation about a fixed axis, even past pi where the
  // axis-angle wraps and the quaternion track changes sign.
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, 1.0, -0.5).normalized();
  const double w = 5.0;  // rad/s: 0.167 rad per 30 Hz frame, 4 turns in total
  const int T = 151;
  RowMatrixXd aa(T, 3);
  for (int t = 0; t < T; ++t) {
    aa.row(t) = matrix_to_axis_angle(axis_angle_to_matrix(Eigen::Vector3d(w * t / 30.0 * n))).transpose();
  }
  const RowMatrixXd y = resample_axis_angle(aa, 30, 50);
  ASSERT_EQ(y.rows(), 251);
  double worst = 0;
  for (int k = 0; k < y.rows(); ++k) {
    const Eigen::Matrix3d expect = axis_angle_to_matrix(Eigen::Vector3d(w * k / 50.0 * n));
    worst = std::max(worst, test::rotation_distance(joint_matrix(y, k, 0), expect));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(MotionResample, SmoothMotionThereAndBack) {
  // 301 frames = 10 s exactly, so the 50 Hz track also ends at 10 s and comes back whole
  // (with 300 frames the last 30 Hz frame, at 9.967 s, lies past the last 50 Hz one).
  const int T = 301;
  const RowMatrixXd aa = smooth_motion(T, 30);
  const RowMatrixXd up = resample_axis_angle(aa, 30, 50);
  ASSERT_EQ(up.rows(), resampled_length(T, 30, 50));
  const RowMatrixXd back = resample_axis_angle(up, 50, 30);
  ASSERT_EQ(back.rows(), T);
  double worst = 0, worst_coincident = 0;
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < 3; ++j) {
      const double d = test::rotation_distance(joint_matrix(aa, t, j), joint_matrix(back, t, j));
      worst = std::max(worst, d);
      // Every 3rd frame at 30 Hz coincides with every 5th at 50 Hz: copied, not blended.
      if (t % 3 == 0) worst_coincident = std::max(worst_coincident, d);
    }
  }
  // Linear interpolation error ~ h^2/8 |f''|: (1/30)^2 / 8 * 0.6 (2 pi 1.1)^2 = 4e-3 per
  // component, twice over (there and back).
  EXPECT_LT(worst, 1e-2);
  EXPECT_GT(worst, 1e-6);  // in-between frames really were interpolated
  EXPECT_LT(worst_coincident, 1e-12);
  // Upsampled frames lie close to the true motion at their own times, and the error is
  // second order in the source frame interval: doubling the source rate quarters it.
  auto upsample_error = [](double src_fps) {
    const RowMatrixXd src = smooth_motion(static_cast<int>(10 * src_fps) + 1, src_fps);
    const RowMatrixXd up = resample_axis_angle(src, src_fps, 50);
    const RowMatrixXd truth = smooth_motion(static_cast<int>(up.rows()), 50);
    double e = 0;
    for (int k = 0; k < up.rows(); ++k) {
      for (int j = 0; j < 3; ++j) {
        e = std::max(e, test::rotation_distance(joint_matrix(up, k, j), joint_matrix(truth, k, j)));
      }
    }
    return e;
  };
  const double e30 = upsample_error(30), e60 = upsample_error(60);
  EXPECT_LT(e30, 1e-2);
  EXPECT_GT(e60 / e30, 0.15);
  EXPECT_LT(e60 / e30, 0.35);
}

TEST(MotionResample, QuaternionSignsDoNotMatter) {
  std::mt19937_64 rng(12);
  const RowMatrixXd aa = smooth_motion(40, 30);
  RowMatrixXd q = axis_angle_to_quat(aa);
  RowMatrixXd flipped = q;
  std::bernoulli_distribution coin(0.5);
  for (int t = 0; t < q.rows(); ++t) {
    for (int j = 0; j < 3; ++j) {
      if (coin(rng)) flipped.block<1, 4>(t, 4 * j) *= -1.0;
    }
  }
  const RowMatrixXd a = resample_quat(q, 30, 50), b = resample_quat(flipped, 30, 50);
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), 12);
  for (int k = 0; k < a.rows(); ++k) {
    for (int j = 0; j < 3; ++j) {
      const Quat qa = a.block<1, 4>(k, 4 * j).transpose(), qb = b.block<1, 4>(k, 4 * j).transpose();
      EXPECT_NEAR(qa.norm(), 1.0, 1e-14);
      EXPECT_LT(test::rotation_distance(quat_to_matrix(qa), quat_to_matrix(qb)), 1e-12);
      // The output track is sign-continuous.
      if (k > 0) {
        EXPECT_GT(qb.dot(Quat(b.block<1, 4>(k - 1, 4 * j).transpose())), 0.0);
      }
    }
  }
}

TEST(MotionResample, RejectsBadInput) {
  EXPECT_THROW(resample_axis_angle(RowMatrixXd::Zero(5, 4), 30, 50), std::invalid_argument);
  EXPECT_THROW(resample_quat(RowMatrixXd::Zero(5, 6), 30, 50), std::invalid_argument);
  EXPECT_THROW(resample_quat(RowMatrixXd::Zero(5, 4), 30, 50), std::invalid_argument);  // zero q
  EXPECT_THROW(resample_linear(RowMatrixXd::Zero(5, 4), 0, 50), std::invalid_argument);
  // One frame stays one frame.
  RowMatrixXd one(1, 3);
  one << 0.1, 0.2, 0.3;
  EXPECT_LT((resample_axis_angle(one, 30, 50) - one).norm(), 1e-15);
}

}  // namespace
}  // namespace sh::motion
