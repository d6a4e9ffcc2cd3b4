// The motion-only emotion classifier: features see what the emotions change, a forest trained
// on windows names held-out clips, and its file round-trips or fails clearly.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/emotion.h"
#include "sh/motion/rotation.h"
#include "sh/testing/testing.h"

using sh::motion::Clip;
using sh::motion::RowMatrixXd;

namespace {

// A "second emotion" made from real motion: the upper arms turned towards the body (arms held
// lower and closer), fingers curled, and the clip played 1.5x faster.
Clip energised(const Clip& c) {
  Clip out = c;
  const int n = static_cast<int>(c.frames() / 1.5);
  out.poses.resize(n, 165);
  out.trans.resize(n, 3);
  for (int t = 0; t < n; ++t) {
    out.poses.row(t) = c.poses.row(static_cast<int>(t * 1.5));
    out.trans.row(t) = c.trans.row(static_cast<int>(t * 1.5));
  }
  for (int t = 0; t < n; ++t) {
    for (int side : {16, 17}) {  // shoulders: raise the upper arm about the forward axis
      const Eigen::Matrix3d r = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(out.poses.block<1, 3>(t, 3 * side).transpose()));
      const double sign = side == 16 ? -1.0 : 1.0;
      const Eigen::Matrix3d lift = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, 0, sign * 0.5));
      out.poses.block<1, 3>(t, 3 * side) = sh::motion::matrix_to_axis_angle(lift * r).transpose();
    }
    for (int k = 75; k < 165; k += 3) out.poses(t, k + 2) += 0.3;  // finger curl
  }
  return out;
}

Clip slice(const Clip& c, int a, int b) {
  Clip out = c;
  out.poses = c.poses.middleRows(a, b - a);
  out.trans = c.trans.middleRows(a, b - a);
  return out;
}

}  // namespace

TEST(EvalEmotion, FeaturesAreInvariantToPlaceAndFacing) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const Clip clip = slice(sh::datasets::read_beat2_npz(npz), 0, 400);
  const auto& body = sh::body::standin_body();
  const RowMatrixXd f = sh::eval::emotion_features(body, clip);
  EXPECT_EQ(f.cols(), sh::eval::kEmotionFeatures);
  EXPECT_EQ(f.rows(), (400 - 120) / 60 + 1);
  // Turned by 90 degrees about the vertical and moved 3 m: the same features.
  Clip moved = clip;
  const Eigen::Matrix3d yaw = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, 1.5707963, 0));
  for (int t = 0; t < moved.frames(); ++t) {
    const Eigen::Matrix3d r0 = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(clip.poses.block<1, 3>(t, 0).transpose()));
    moved.poses.block<1, 3>(t, 0) = sh::motion::matrix_to_axis_angle(yaw * r0).transpose();
  }
  // Translation must turn with the body about the pelvis' rest position; compare via FK instead:
  // rotate the FK joints directly.
  RowMatrixXd joints = sh::body::joint_positions(body, clip.betas, clip.poses, clip.trans);
  RowMatrixXd turned = joints;
  for (int t = 0; t < joints.rows(); ++t)
    for (int j = 0; j < 55; ++j)
      turned.block<1, 3>(t, 3 * j) = (yaw * joints.block<1, 3>(t, 3 * j).transpose() + Eigen::Vector3d(3, 0, -1)).transpose();
  const RowMatrixXd a = sh::eval::emotion_features(joints, clip.poses);
  const RowMatrixXd b = sh::eval::emotion_features(turned, moved.poses);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(EvalEmotion, NamesHeldOutClipsAndRoundTripsItsFile) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const Clip clip = sh::datasets::read_beat2_npz(npz);
  const auto& body = sh::body::standin_body();
  // The clip as emotion 0 and its altered copy as emotion 2 (anger), each cut into 8 pieces:
  // even pieces train, odd pieces are held out (the speaker's activity drifts over the clip, so
  // a first-part / last-part split would test that drift instead).
  const Clip e = energised(clip);
  std::vector<Clip> train, a_test, b_test;
  for (const auto& [source, label] : {std::pair<const Clip*, int>{&clip, 0}, {&e, 2}}) {
    const int piece = source->frames() / 8;
    for (int k = 0; k < 8; ++k) {
      Clip p = slice(*source, k * piece, (k + 1) * piece);
      p.emotion = label;
      (k % 2 == 0 ? train : (label == 0 ? a_test : b_test)).push_back(p);
    }
  }
  sh::eval::EmotionTrainOptions options;  // short windows: a piece is only 5-8 s
  options.features.window = 60;
  options.features.stride = 20;
  const sh::eval::EmotionClassifier c = sh::eval::EmotionClassifier::train(body, train, options);
  std::vector<int> va(8, 0), vb(8, 0);
  int right = 0;
  for (const Clip& p : a_test) {
    right += c.predict(body, p) == 0;
    const std::vector<int> v = c.votes(sh::eval::emotion_features(body, p, options.features));
    for (int k = 0; k < 8; ++k) va[k] += v[k];
  }
  for (const Clip& p : b_test) {
    right += c.predict(body, p) == 2;
    const std::vector<int> v = c.votes(sh::eval::emotion_features(body, p, options.features));
    for (int k = 0; k < 8; ++k) vb[k] += v[k];
  }
  EXPECT_EQ(right, 8) << "held-out pieces named right";
  std::cout << "held-out windows: neutral " << va[0] << "/" << va[0] + va[2] << " right, energised " << vb[2] << "/"
            << vb[0] + vb[2] << " right\n";
  EXPECT_GE(va[0], 0.8 * (va[0] + va[2]));
  EXPECT_GE(vb[2], 0.8 * (vb[0] + vb[2]));

  const auto dir = sh::testing::temp_dir("emotion_classifier");
  c.save(dir / "c.yml");
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);
  const sh::eval::EmotionClassifier back = sh::eval::EmotionClassifier::load(dir / "c.yml");
  EXPECT_EQ(back.votes(sh::eval::emotion_features(body, b_test[0], options.features)),
            c.votes(sh::eval::emotion_features(body, b_test[0], options.features)));
  EXPECT_EQ(back.feature_options().window, 60);
  EXPECT_EQ(back.feature_options().stride, 20);
}

TEST(EvalEmotion, BadFilesAndInputAreClearErrors) {
  const auto dir = sh::testing::temp_dir("emotion_bad");
  EXPECT_SH_ERROR(sh::eval::EmotionClassifier::load(dir / "missing.yml"), "missing.yml", "");
  std::ofstream(dir / "other.yml") << "%YAML:1.0\n---\nformat: something-else\n";
  EXPECT_SH_ERROR(sh::eval::EmotionClassifier::load(dir / "other.yml"), "other.yml", "not an emotion classifier");
  std::ofstream(dir / "garbage.yml") << "\x01\x02 not yaml {{{";
  EXPECT_THROW(sh::eval::EmotionClassifier::load(dir / "garbage.yml"), sh::Error);
  EXPECT_THROW(sh::eval::emotion_features(RowMatrixXd::Zero(10, 165), RowMatrixXd::Zero(9, 165)), std::invalid_argument);
  EXPECT_THROW(sh::eval::EmotionClassifier::train(RowMatrixXd::Zero(4, sh::eval::kEmotionFeatures), {1, 1, 1, 1}),
               sh::Error);
}
