// The SMPL-X npz loader against procedural model files with the real files' keys, dtypes and
// shapes (the licensed model itself is never needed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

#include "body_testing.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/io/npy.h"
#include "sh/testing/testing.h"

namespace sh::body {
namespace {

using test::kJ;
using test::RowMatrixXd;

const RowMatrixXd& standin_joints() { return standin_body().rest_joints; }

std::filesystem::path write_model(const std::string& name, const io::NpzMembers& members,
                                  bool compressed = false) {
  const std::filesystem::path path = sh::testing::temp_dir("body_smplx") / name;
  io::write_npz(path, members, compressed);
  return path;
}

RowMatrixXd dense(const Eigen::SparseMatrix<double, Eigen::RowMajor>& s) { return RowMatrixXd(s); }

double max_abs(const Eigen::Ref<const Eigen::MatrixXd>& a) {
  return a.size() == 0 ? 0.0 : a.cwiseAbs().maxCoeff();
}

// The error a bad file gives, checked for naming the file and the key.
void expect_error(const std::filesystem::path& path, const std::string& key,
                  const std::string& what) {
  try {
    load_smplx(path);
    FAIL() << "loading " << path << " should fail (" << what << ")";
  } catch (const sh::Error& e) {
    EXPECT_EQ(e.path(), path.string());
    EXPECT_NE(e.problem().find("'" + key + "'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find(what), std::string::npos) << e.what();
  }
}

TEST(BodySmplxLoader, V11ColumnSplit) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 11);
  const auto path = write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s));
  const BodyModel m = load_smplx(path);
  EXPECT_EQ(m.num_vertices(), s.V);
  EXPECT_EQ(m.gender, "neutral");
  EXPECT_EQ(m.num_betas(), 300);
  EXPECT_EQ(m.num_expressions(), 100);
  EXPECT_EQ(max_abs(m.shapedirs - s.shapedirs.leftCols(300)), 0.0);
  EXPECT_EQ(max_abs(m.exprdirs - s.shapedirs.middleCols(300, 100)), 0.0);
  EXPECT_EQ(max_abs(m.posedirs - s.posedirs), 0.0);
  EXPECT_EQ(max_abs(m.v_template - s.v_template), 0.0);
  EXPECT_EQ(max_abs(dense(m.weights) - s.weights), 0.0);
  EXPECT_EQ(max_abs(dense(m.j_regressor) - s.j_regressor), 0.0);
  EXPECT_EQ((m.faces - s.f).cwiseAbs().maxCoeff(), 0);
  EXPECT_EQ(max_abs(m.hands_mean_left - s.hands_meanl), 0.0);
  EXPECT_EQ(max_abs(m.hands_mean_right - s.hands_meanr), 0.0);
  EXPECT_EQ(m.parents, motion::kParents);
  // Zeros are pruned from the dense npz arrays: 4 regressor entries per joint, <= 2 weights.
  EXPECT_EQ(m.j_regressor.nonZeros(), 4 * kJ);
  EXPECT_EQ(m.weights.nonZeros(), 4 + 2 * 4 * (kJ - 1));

  SmplxOptions o;
  o.num_betas = 16;
  o.num_expressions = 50;
  const BodyModel m2 = load_smplx(path, o);
  EXPECT_EQ(m2.num_betas(), 16);
  EXPECT_EQ(m2.num_expressions(), 50);
  EXPECT_EQ(max_abs(m2.shapedirs - s.shapedirs.leftCols(16)), 0.0);
  EXPECT_EQ(max_abs(m2.exprdirs - s.shapedirs.middleCols(300, 50)), 0.0);
  EXPECT_EQ(m2.joint_shapedirs.cols(), 16);
}

TEST(BodySmplxLoader, V10ColumnSplit) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 12);
  const auto path = write_model("SMPLX_NEUTRAL.npz", test::to_members(s), /*compressed=*/true);
  const BodyModel m = load_smplx(path);  // asks for 300 + 100, the file has 10 + 10
  EXPECT_EQ(m.num_betas(), 10);
  EXPECT_EQ(m.num_expressions(), 10);
  EXPECT_EQ(max_abs(m.shapedirs - s.shapedirs.leftCols(10)), 0.0);
  EXPECT_EQ(max_abs(m.exprdirs - s.shapedirs.middleCols(10, 10)), 0.0);

  SmplxOptions o;
  o.num_betas = 4;
  o.num_expressions = 5;
  const BodyModel m2 = load_smplx(path, o);
  EXPECT_EQ(max_abs(m2.shapedirs - s.shapedirs.leftCols(4)), 0.0);
  EXPECT_EQ(max_abs(m2.exprdirs - s.shapedirs.middleCols(10, 5)), 0.0);
}

TEST(BodySmplxLoader, RestJointsAreRegressedFromTheTemplate) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 13);
  const BodyModel m = load_smplx(write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s)));
  const RowMatrixXd J = s.j_regressor * s.v_template;
  EXPECT_LT(max_abs(m.rest_joints - J), 1e-12);
  EXPECT_LT(max_abs(m.rest_joints - standin_joints()), 1e-6);  // float32 storage

  // The skeleton-only path (joint_shapedirs) equals regressing the shaped vertices.
  std::mt19937 rng(5);
  const Eigen::VectorXd betas = test::random_vector(&rng, 300, 1.0);
  const RowMatrixXd v = shaped_vertices(m, betas, Eigen::VectorXd());
  const RowMatrixXd direct = s.j_regressor * v;
  EXPECT_LT(max_abs(shaped_joints(m, betas) - direct), 1e-12);
  EXPECT_GT(max_abs(direct - J), 1e-3);  // the betas did move the joints
}

TEST(BodySmplxLoader, FlatHandMeanAddsExactlyTheMeanHand) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 14);
  const auto path = write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s));
  SmplxOptions o;
  o.flat_hand_mean = true;
  const BodyModel flat = load_smplx(path, o);
  const BodyModel meaned = load_smplx(path);  // the default: flat_hand_mean = false
  ASSERT_FALSE(meaned.flat_hand_mean);

  std::mt19937 rng(6);
  const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.3);
  Eigen::VectorXd pose_plus_mean = pose;
  pose_plus_mean.segment(75, 45) += s.hands_meanl;
  pose_plus_mean.segment(120, 45) += s.hands_meanr;
  const Eigen::Vector3d trans(0.1, 0.9, -0.2);

  BodyState a, b, c;
  forward_kinematics(meaned, Eigen::VectorXd(), pose, trans, &a);
  forward_kinematics(flat, Eigen::VectorXd(), pose_plus_mean, trans, &b);
  forward_kinematics(flat, Eigen::VectorXd(), pose, trans, &c);
  EXPECT_EQ(max_abs(a.joints - b.joints), 0.0);

  // Without the mean only the finger joints move (their tips: the finger 2/3 joints); the
  // body, jaw and eyes are untouched.
  EXPECT_EQ(max_abs(a.joints.topRows(25) - c.joints.topRows(25)), 0.0);
  EXPECT_GT(max_abs(a.joints.bottomRows(30) - c.joints.bottomRows(30)), 1e-3);
  // And the difference is the mean-hand rotation: local rotation of each finger joint.
  for (int j = 25; j < kJ; ++j) {
    const int p = motion::kParents[j];
    const Eigen::Matrix3d local = a.global_rot[p].transpose() * a.global_rot[j];
    const Eigen::Vector3d aa = pose_plus_mean.segment<3>(3 * j);
    EXPECT_LT(max_abs(local - test::reference_rotation(aa)), 1e-12) << "joint " << j;
  }
}

TEST(BodySmplxLoader, ForwardKinematicsMatchesIndependentComposition) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 15);
  const BodyModel m = load_smplx(write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s)));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd betas = test::random_vector(&rng, 20, 1.0);
    const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.6);
    const Eigen::Vector3d trans = test::random_vector(&rng, 3, 1.0);
    BodyState st;
    forward_kinematics(m, betas, pose, trans, &st);
    const RowMatrixXd J = s.j_regressor * shaped_vertices(m, betas, Eigen::VectorXd());
    const auto G = test::reference_fk(J, test::with_mean_hands(m, pose));
    for (int j = 0; j < kJ; ++j) {
      const Eigen::Vector3d want = G[j].topRightCorner<3, 1>() + trans;
      EXPECT_LT((st.joints.row(j).transpose() - want).norm(), 1e-12) << "joint " << j;
      EXPECT_LT(max_abs(st.global_rot[j] - G[j].topLeftCorner<3, 3>()), 1e-12);
      EXPECT_LT(max_abs(st.global[j].matrix() - G[j]), 1e-12);
    }
  }
}

TEST(BodySmplxLoader, PoseBlendShapesVanishAtZeroPoseAndAreLinearInRotations) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 16);
  const BodyModel m = load_smplx(write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s)));
  std::mt19937 rng(8);
  const Eigen::VectorXd betas = test::random_vector(&rng, 300, 1.0);
  const Eigen::VectorXd expr = test::random_vector(&rng, 100, 1.0);
  const RowMatrixXd v_shaped = shaped_vertices(m, betas, expr);

  // Zero pose with the mean hand off: every R_j = I, so the correctives are exactly 0.
  SmplxOptions o;
  o.flat_hand_mean = true;
  const BodyModel flat = load_smplx(write_model("SMPLX_NEUTRAL_2020.npz", test::to_members(s)), o);
  BodyState st;
  skin(flat, betas, expr, Eigen::VectorXd::Zero(165), Eigen::Vector3d::Zero(), &st);
  EXPECT_LT(max_abs(st.vertices - v_shaped), 1e-12);

  // A random pose against the textbook formula with the dense arrays of the file.
  const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.5);
  const Eigen::Vector3d trans(0.3, 1.1, -0.4);
  skin(m, betas, expr, pose, trans, &st);
  const RowMatrixXd J = s.j_regressor * v_shaped;
  const Eigen::MatrixXd P = s.posedirs;
  const RowMatrixXd want =
      test::reference_lbs(v_shaped, J, P, s.weights, test::with_mean_hands(m, pose), trans);
  EXPECT_LT(max_abs(st.vertices - want), 1e-10);
  // The joints of skin() include the expressions through the regressor, as in SMPL-X.
  EXPECT_LT(max_abs(st.rest_joints - J), 1e-12);

  // The correctives are really in there: without them the result differs.
  const RowMatrixXd no_correctives = test::reference_lbs(v_shaped, J, Eigen::MatrixXd(), s.weights,
                                                         test::with_mean_hands(m, pose), trans);
  EXPECT_GT(max_abs(st.vertices - no_correctives), 1e-3);
}

TEST(BodySmplxLoader, AcceptsTransposedPosedirs) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 17);
  io::NpzMembers members = test::to_members(s);
  const RowMatrixXd Pt = s.posedirs.transpose();
  members["posedirs"] = io::make_array(Pt, io::DType::kF4);  // (486, 3V)
  const BodyModel m = load_smplx(write_model("transposed.npz", members));
  EXPECT_EQ(max_abs(m.posedirs - s.posedirs), 0.0);
}

TEST(BodySmplxLoader, GenderFromMemberOrFileName) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 18);
  io::NpzMembers members = test::to_members(s);
  EXPECT_EQ(load_smplx(write_model("SMPLX_FEMALE.npz", members)).gender, "female");
  EXPECT_EQ(load_smplx(write_model("smplx_male_2020.npz", members)).gender, "male");
  members["gender"] = io::make_string("male");
  EXPECT_EQ(load_smplx(write_model("model.npz", members)).gender, "male");
  EXPECT_EQ(load_body("").name, "standin");
}

TEST(BodySmplxLoaderBadFile, MissingKey) {
  io::NpzMembers members = test::to_members(test::make_synthetic(standin_joints(), 20, 19));
  members.erase("J_regressor");
  expect_error(write_model("missing.npz", members), "J_regressor", "missing");
}

TEST(BodySmplxLoaderBadFile, WrongShapedirsShape) {
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 20);
  io::NpzMembers members = test::to_members(s);
  // (V, 2, 30): the values of a different layout.
  members["shapedirs"] = io::make_array(test::flat(s.shapedirs), {s.V, 2, 30}, io::DType::kF4);
  expect_error(write_model("shapedirs.npz", members), "shapedirs", "shape (220, 2, 30)");
}

TEST(BodySmplxLoaderBadFile, NaNInTemplate) {
  test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 21);
  s.v_template(17, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_error(write_model("nan.npz", test::to_members(s)), "v_template", "non-finite");
}

TEST(BodySmplxLoaderBadFile, KintreeWithWrongParents) {
  io::NpzMembers members = test::to_members(test::make_synthetic(standin_joints(), 20, 22));
  std::vector<double> kintree(2 * kJ);
  for (int j = 0; j < kJ; ++j) {
    kintree[j] = j == 0 ? 4294967295.0 : motion::kParents[j];
    kintree[kJ + j] = j;
  }
  kintree[5] = 1;  // right_knee under left_hip
  members["kintree_table"] = io::make_array(kintree, {2, kJ}, io::DType::kI8);
  expect_error(write_model("kintree.npz", members), "kintree_table", "joint 5 (right_knee)");
}

TEST(BodySmplxLoaderBadFile, FaceIndexOutOfRange) {
  test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 23);
  s.f(3, 2) = s.V;
  expect_error(write_model("faces.npz", test::to_members(s)), "f", "outside");
}

TEST(BodySmplxLoaderBadFile, WeightsNotPartitionOfUnity) {
  test::SyntheticModel s = test::make_synthetic(standin_joints(), 20, 24);
  s.weights(9, 3) += 0.5;
  expect_error(write_model("weights.npz", test::to_members(s)), "weights", "row 9");
}

// A file written by numpy itself (when /usr/bin/python3 has numpy): savez with pickled
// object members (joint2num, part2num, as the real files have) and a Fortran-order array.
TEST(BodySmplxLoader, ReadsNumpyWrittenFile) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "needs /usr/bin/python3 with numpy";
  }
  const test::SyntheticModel s = test::make_synthetic(standin_joints(), 400, 25);
  const auto dir = sh::testing::temp_dir("body_numpy");
  const auto source = dir / "source.npz";
  io::write_npz(source, test::to_members(s), false);
  const auto target = dir / "SMPLX_MALE.npz";
  const auto script = dir / "convert.py";
  {
    std::ofstream py(script);
    py << "import sys, numpy as np\n"
          "src = np.load(sys.argv[1])\n"
          "out = {k: src[k] for k in src.files}\n"
          "out['posedirs'] = np.asfortranarray(out['posedirs'])\n"
          "out['joint2num'] = np.array({'pelvis': 0, 'left_hip': 1}, dtype=object)\n"
          "out['part2num'] = np.array({'body': 0}, dtype=object)\n"
          "np.savez(sys.argv[2], **out)\n";
  }
  const std::string cmd =
      "/usr/bin/python3 " + script.string() + " " + source.string() + " " + target.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  const BodyModel m = load_smplx(target);
  const BodyModel ref = load_smplx(source);
  EXPECT_EQ(m.gender, "male");
  EXPECT_EQ(max_abs(m.posedirs - ref.posedirs), 0.0);
  EXPECT_EQ(max_abs(m.shapedirs - ref.shapedirs), 0.0);
  EXPECT_EQ(max_abs(m.exprdirs - ref.exprdirs), 0.0);
  EXPECT_EQ(max_abs(m.rest_joints - ref.rest_joints), 0.0);
  EXPECT_EQ(max_abs(dense(m.weights) - dense(ref.weights)), 0.0);
}

}  // namespace
}  // namespace sh::body
