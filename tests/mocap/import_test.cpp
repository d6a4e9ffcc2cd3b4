// Public skeleton formats into SMPL-X: BVH as virtual markers, glove fingers, AMASS npz.
#include <gtest/gtest.h>

#include <cmath>

#include "mocap_test_util.h"
#include "sh/io/npy.h"
#include "sh/mocap/filter.h"
#include "sh/mocap/skeleton_import.h"
#include "sh/motion/rotation.h"

namespace sh::mocap {
namespace {

TEST(Import, CmuBvhFitsAsJointMarkers) {
  SH_REQUIRE_SHARED(path, "mocap/cmu_01_01.bvh");
  const io::BvhMotion bvh = io::read_bvh(path);
  const JointMap map = detect_joint_map(bvh);
  EXPECT_EQ(map, builtin_joint_map("cmu"));
  const io::MarkerTrajectories joints = bvh_joint_markers(bvh, map, 0.0, body::standin_body());
  EXPECT_EQ(joints.num_markers(), 22);
  // 10 s of it at 30 fps is enough to see the fit hold.
  io::MarkerTrajectories at30 = resample_markers(joints, 30.0);
  at30.positions.conservativeResize(300, Eigen::NoChange);
  FitOptions options;
  options.min_markers = 8;
  const MarkerLayout layout = joint_marker_layout(map);
  const SubjectFit subject = fit_subject(body::standin_body(), layout, at30, options);
  const FrameFits fits = fit_frames(body::standin_body(), subject, at30, options);
  std::printf("CMU 01_01: 300 frames, joint-marker RMS %.2f mm, betas[0] %.3f\n", 1e3 * fits.rms_m, subject.betas(0));
  EXPECT_LT(fits.rms_m, 0.02);
  EXPECT_TRUE(fits.unfitted_frames.empty());
  EXPECT_THROW(builtin_joint_map("vicon"), std::invalid_argument);
}

TEST(Import, GloveFingersAreRelativeToTheCalibrationFrame) {
  // A glove export in the Noitom/Mixamo naming: the left index's first joint turns 30 degrees
  // about Z in frame 1 and 60 in frame 2, the right thumb's last joint 20 degrees about X in frame 2.
  const std::string text =
      "HIERARCHY\nROOT LeftHand\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
      " JOINT LeftHandIndex1\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n"
      "  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n JOINT RightHandThumb3\n {\n  OFFSET -1 0 0\n"
      "  CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET -1 0 0\n  }\n }\n}\n"
      "MOTION\nFrames: 3\nFrame Time: 0.0333333\n0 0 0 0 0 0 0 0 0\n0 0 0 30 0 0 0 0 0\n0 0 0 60 0 0 0 0 20\n";
  const io::BvhMotion bvh = io::parse_bvh(text, "glove.bvh");
  const motion::RowMatrixXd hands = glove_hand_poses(bvh, 0);
  ASSERT_EQ(hands.rows(), 3);
  ASSERT_EQ(hands.cols(), 90);
  const double deg = M_PI / 180.0;
  EXPECT_LT(hands.row(0).norm(), 1e-12);
  EXPECT_NEAR(hands(1, 2), 30 * deg, 1e-9);  // left index1 = left hand joint 0, z
  EXPECT_NEAR(hands(2, 2), 60 * deg, 1e-9);
  // Right thumb3: right hand block at 45, thumb is the 5th finger (index 4), third joint.
  const int col = 45 + 3 * (3 * 4 + 2);
  EXPECT_NEAR(hands(2, col), 20 * deg, 1e-9);
  EXPECT_NEAR(hands.row(2).norm(), std::hypot(60 * deg, 20 * deg), 1e-9);  // nothing else moved
  // Relative to another calibration frame, that frame is the zero pose instead.
  EXPECT_LT(glove_hand_poses(bvh, 2).row(2).norm(), 1e-12);
  EXPECT_NEAR(glove_hand_poses(bvh, 2)(0, 2), -60 * deg, 1e-9);
  EXPECT_THROW(glove_hand_poses(bvh, 3), std::invalid_argument);
}

TEST(Import, MixamoFingerRigReadsAsGloveHands) {
  SH_REQUIRE_SHARED(path, "mocap/mixamo_fingers.bvh");
  const io::BvhMotion bvh = io::read_bvh(path);
  const motion::RowMatrixXd hands = glove_hand_poses(bvh, 0);
  EXPECT_EQ(hands.rows(), bvh.num_frames());
  EXPECT_TRUE(hands.allFinite());
  // The take holds its fingers still: relative to frame 0 they stay within a milliradian.
  EXPECT_LT(hands.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Import, AmassZUpBecomesYUpAboutThePelvis) {
  // A Z-up AMASS-style file made here: the body turned +90 degrees about X (Y up -> Z up).
  const body::BodyModel& body = body::standin_body();
  const int T = 24;
  motion::RowMatrixXd poses = motion::RowMatrixXd::Zero(T, 156), trans(T, 3);
  Eigen::Matrix3d P;  // Y up -> Z up
  P << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  for (int t = 0; t < T; ++t) {
    const Eigen::Matrix3d R = P * motion::axis_angle_to_matrix(Eigen::Vector3d(0.0, 0.1 * t, 0.0));
    poses.block<1, 3>(t, 0) = motion::matrix_to_axis_angle(R).transpose();
    poses(t, 3 * 18 + 2) = 0.5;  // left elbow bent (joint 18, SMPL+H keeps the body order)
    trans.row(t) << 0.01 * t, 0.2, 0.9;
  }
  io::NpzMembers m;
  m["poses"] = io::make_array(poses, io::DType::kF8);
  m["trans"] = io::make_array(trans, io::DType::kF8);
  m["mocap_framerate"] = io::make_scalar(60.0, io::DType::kF8);
  const auto dir = testing::temp_dir("amass");
  io::write_npz(dir / "walk_poses.npz", m);
  const motion::Clip clip = read_amass_npz(dir / "walk_poses.npz", body);
  EXPECT_EQ(clip.frames(), 12);  // 60 -> 30 fps
  // Joint positions: the file's (Z up) turned to Y up must equal the clip's.
  motion::RowMatrixXd full = motion::RowMatrixXd::Zero(T, motion::kPoseDims);
  full.leftCols(66) = poses.leftCols(66);
  const motion::RowMatrixXd zup = body::joint_positions(body, {}, full, trans);
  const motion::RowMatrixXd yup = body::joint_positions(body, {}, clip.poses, clip.trans);
  for (int k = 0; k < clip.frames(); ++k) {
    for (int j = 0; j < motion::kNumJoints; ++j) {
      const Eigen::Vector3d a = P.transpose() * zup.block<1, 3>(2 * k, 3 * j).transpose();
      EXPECT_LT((a - yup.block<1, 3>(k, 3 * j).transpose()).norm(), 1e-6) << "frame " << k << " joint " << j;
    }
  }
  // A file with the wrong pose width names itself and the array.
  m["poses"] = io::make_array(motion::RowMatrixXd::Zero(T, 72), io::DType::kF8);
  io::write_npz(dir / "bad.npz", m);
  EXPECT_SH_ERROR(read_amass_npz(dir / "bad.npz", body), "bad.npz", "poses", "72");
}

}  // namespace
}  // namespace sh::mocap
