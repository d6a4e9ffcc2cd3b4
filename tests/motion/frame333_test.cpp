#include "sh/motion/frame333.h"

#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "motion_test_util.h"
#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"

namespace sh::motion {
namespace {

using test::kPi;

RowMatrixXd random_poses(std::mt19937_64& rng, int T) {
  RowMatrixXd poses(T, kPoseDims);
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      poses.block<1, 3>(t, 3 * j) = test::random_axis_angle(rng, kPi).transpose();
    }
  }
  return poses;
}

// A walking root: x and z a random walk of ~1 cm steps from an arbitrary start, height
// around 1.3 m.
RowMatrixXd random_walk(std::mt19937_64& rng, int T) {
  std::normal_distribution<double> step(0.0, 0.01), bob(0.0, 0.02);
  RowMatrixXd trans(T, 3);
  trans.row(0) << 0.73, 1.30, -2.41;
  for (int t = 1; t < T; ++t) {
    trans(t, 0) = trans(t - 1, 0) + step(rng);
    trans(t, 2) = trans(t - 1, 2) + step(rng);
    trans(t, 1) = 1.30 + bob(rng);
  }
  return trans;
}

TEST(MotionFrame333, RoundTripRandomPosesAndWalk) {
  std::mt19937_64 rng(11);
  const int T = 300;
  const RowMatrixXd poses = random_poses(rng, T);
  const RowMatrixXd trans = random_walk(rng, T);
  const RowMatrixXd frames = encode_frames(poses, trans);
  ASSERT_EQ(frames.rows(), T);
  ASSERT_EQ(frames.cols(), kFrameDims);
  const DecodedFrames back = decode_frames(frames, Eigen::Vector2d(trans(0, 0), trans(0, 2)));
  ASSERT_EQ(back.poses.rows(), T);
  ASSERT_EQ(back.poses.cols(), kPoseDims);
  double worst_R = 0;
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Matrix3d A = axis_angle_to_matrix(Eigen::Vector3d(poses.block<1, 3>(t, 3 * j).transpose()));
      const Eigen::Matrix3d B = axis_angle_to_matrix(Eigen::Vector3d(back.poses.block<1, 3>(t, 3 * j).transpose()));
      worst_R = std::max(worst_R, (A - B).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst_R, 1e-9);
  EXPECT_LT((back.trans - trans).cwiseAbs().maxCoeff(), 1e-9);
  // Without the origin, the decoded walk starts at (0, h, 0) and is otherwise the same shape.
  const DecodedFrames rel = decode_frames(frames);
  EXPECT_EQ(rel.trans(0, 0), 0.0);
  EXPECT_EQ(rel.trans(0, 2), 0.0);
  for (int t = 0; t < T; ++t) {
    EXPECT_NEAR(rel.trans(t, 0), trans(t, 0) - trans(0, 0), 1e-9);
    EXPECT_NEAR(rel.trans(t, 1), trans(t, 1), 1e-15);
    EXPECT_NEAR(rel.trans(t, 2), trans(t, 2) - trans(0, 2), 1e-9);
  }
}

TEST(MotionFrame333, RootColumnsFollowGestureLsm) {
  RowMatrixXd trans(4, 3);
  trans << 1.0, 1.3, 2.0,  //
      1.5, 1.2, 1.0,       //
      1.75, 1.1, 4.0,      //
      1.0, 1.0, 4.0;
  const RowMatrixXd root = encode_root(trans);
  RowMatrixXd expect(4, 3);
  expect << 0.5, 1.3, -1.0,  // frame 0 repeats frame 1's delta; h is absolute
      0.5, 1.2, -1.0,        //
      0.25, 1.1, 3.0,        //
      -0.75, 1.0, 0.0;
  EXPECT_LT((root - expect).cwiseAbs().maxCoeff(), 1e-15);
  // Deltas are per frame, not per second, and ignore frame 0's absolute x, z.
  RowMatrixXd shifted = trans;
  shifted.col(0).array() += 10.0;
  shifted.col(2).array() -= 3.0;
  EXPECT_LT((encode_root(shifted) - root).cwiseAbs().maxCoeff(), 1e-14);
  // Decoding integrates from the origin and ignores dx[0].
  const RowMatrixXd back = decode_root(root, Eigen::Vector2d(1.0, 2.0));
  EXPECT_LT((back - trans).cwiseAbs().maxCoeff(), 1e-15);
  RowMatrixXd changed = root;
  changed(0, 0) = 99.0;
  EXPECT_EQ(decode_root(changed, Eigen::Vector2d(1.0, 2.0)), back);
}

TEST(MotionFrame333, SingleAndZeroFrames) {
  RowMatrixXd one(1, 3);
  one << 0.4, 1.25, -0.7;
  const RowMatrixXd r = encode_root(one);
  EXPECT_EQ(r(0, 0), 0.0);
  EXPECT_EQ(r(0, 1), 1.25);
  EXPECT_EQ(r(0, 2), 0.0);
  EXPECT_EQ(decode_root(r, Eigen::Vector2d(0.4, -0.7)), one);
  const RowMatrixXd f = encode_frames(RowMatrixXd::Zero(1, kPoseDims), one);
  EXPECT_EQ(f.rows(), 1);
  EXPECT_EQ(encode_frames(RowMatrixXd(0, kPoseDims), RowMatrixXd(0, 3)).rows(), 0);
  EXPECT_EQ(decode_frames(RowMatrixXd(0, kFrameDims)).trans.rows(), 0);
}

TEST(MotionFrame333, JointLayout) {
  // The rest pose is identity 6D everywhere; posing joint 7 changes only columns 42..47.
  RowMatrixXd poses = RowMatrixXd::Zero(2, kPoseDims);
  poses.block<1, 3>(1, 3 * 7) << 0.1, -0.4, 0.2;
  const RowMatrixXd f = encode_frames(poses, RowMatrixXd::Zero(2, 3));
  for (int j = 0; j < kNumJoints; ++j) {
    const RowMatrixXd id = (RowMatrixXd(1, 6) << 1, 0, 0, 0, 1, 0).finished();
    EXPECT_EQ(RowMatrixXd(f.block(0, 6 * j, 1, 6)), id) << j;
    if (j != 7) {
      EXPECT_EQ(RowMatrixXd(f.block(1, 6 * j, 1, 6)), id) << j;
    }
  }
  const Vector6d d = matrix_to_6d(axis_angle_to_matrix(Eigen::Vector3d(0.1, -0.4, 0.2)));
  EXPECT_EQ(Vector6d(f.block<1, 6>(1, 42).transpose()), d);
}

TEST(MotionFrame333, RejectsBadShapes) {
  auto message = [](auto&& fn) -> std::string {
    try {
      fn();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const std::string m1 = message([] { encode_frames(RowMatrixXd(5, 156), RowMatrixXd(5, 3)); });
  EXPECT_NE(m1.find("165"), std::string::npos) << m1;
  EXPECT_NE(m1.find("5 x 156"), std::string::npos) << m1;
  const std::string m2 = message([] { encode_frames(RowMatrixXd(5, 165), RowMatrixXd(4, 3)); });
  EXPECT_NE(m2.find("frames"), std::string::npos) << m2;
  EXPECT_THROW(encode_frames(RowMatrixXd(5, 165), RowMatrixXd(5, 2)), std::invalid_argument);
  EXPECT_THROW(encode_root(RowMatrixXd(5, 4)), std::invalid_argument);
  EXPECT_THROW(decode_root(RowMatrixXd(5, 2)), std::invalid_argument);
  const std::string m3 = message([] { decode_frames(RowMatrixXd(3, 330)); });
  EXPECT_NE(m3.find("333"), std::string::npos) << m3;
}

}  // namespace
}  // namespace sh::motion
