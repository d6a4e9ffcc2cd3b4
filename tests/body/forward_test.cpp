// FK and LBS on the built-in stand-in: the analytic checks of body-data-mocap.md 1.8 (c).
#include "sh/body/forward.h"

#include <gtest/gtest.h>

#include <chrono>
#include <iostream>

#include "body_testing.h"
#include "sh/body/model.h"

namespace sh::body {
namespace {

using test::kJ;
using test::RowMatrixXd;

double max_abs(const Eigen::Ref<const Eigen::MatrixXd>& a) { return a.cwiseAbs().maxCoeff(); }

TEST(BodyForward, RestPoseReturnsRestJointsExactly) {
  const BodyModel& m = standin_body();
  BodyState st;
  forward_kinematics(m, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(165),
                     Eigen::Vector3d::Zero(), &st);
  EXPECT_EQ(max_abs(st.joints - m.rest_joints), 0.0);  // bit for bit
  EXPECT_EQ(max_abs(st.rest_joints - m.rest_joints), 0.0);
  for (int j = 0; j < kJ; ++j) EXPECT_TRUE(st.global_rot[j].isIdentity(0.0));

  // A translation moves every joint by exactly that.
  const Eigen::Vector3d t(0.5, 1.0, -2.0);
  forward_kinematics(m, Eigen::VectorXd(), Eigen::VectorXd::Zero(165), t, &st);
  EXPECT_LT(max_abs(st.joints - (m.rest_joints.rowwise() + t.transpose())), 1e-15);
}

TEST(BodyForward, MatchesIndependentComposition) {
  const BodyModel& m = standin_body();
  std::mt19937 rng(1);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd betas = test::random_vector(&rng, 2, 1.0);
    const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.7);
    const Eigen::Vector3d trans = test::random_vector(&rng, 3, 1.0);
    BodyState st;
    forward_kinematics(m, betas, pose, trans, &st);
    const auto G = test::reference_fk(shaped_joints(m, betas), pose);
    for (int j = 0; j < kJ; ++j) {
      EXPECT_LT((st.joints.row(j).transpose() - (G[j].topRightCorner<3, 1>() + trans)).norm(),
                1e-12);
      EXPECT_LT(max_abs(st.global[j].matrix() - G[j]), 1e-12);
    }
  }
}

TEST(BodyForward, IdentityPoseSkinsToTheShapedTemplate) {
  const BodyModel& m = standin_body();
  const Eigen::Vector2d betas(0.8, -0.6);
  BodyState st;
  skin(m, betas, Eigen::VectorXd(), Eigen::VectorXd::Zero(165), Eigen::Vector3d::Zero(), &st);
  const RowMatrixXd shaped = shaped_vertices(m, betas, Eigen::VectorXd());
  EXPECT_GT(max_abs(shaped - m.v_template), 0.01);  // the betas do change the mesh
  EXPECT_LT(max_abs(st.vertices - shaped), 1e-12);
  const Eigen::Vector3d t(0.1, -0.2, 0.3);
  skin(m, betas, Eigen::VectorXd(), Eigen::VectorXd::Zero(165), t, &st);
  EXPECT_LT(max_abs(st.vertices - (shaped.rowwise() + t.transpose())), 1e-12);
}

TEST(BodyForward, OneHotWeightsAreRigidJointTransforms) {
  BodyModel m = standin_body();
  const int V = m.num_vertices();
  // Each vertex bound to one joint (spread over all 55).
  std::vector<Eigen::Triplet<double>> t;
  std::vector<int> owner(V);
  for (int v = 0; v < V; ++v) {
    owner[v] = (v * 7) % kJ;
    t.emplace_back(v, owner[v], 1.0);
  }
  m.weights.setZero();
  m.weights.setFromTriplets(t.begin(), t.end());

  std::mt19937 rng(2);
  const Eigen::VectorXd betas = test::random_vector(&rng, 2, 1.0);
  const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.8);
  const Eigen::Vector3d trans(0.2, 0.9, 0.4);
  BodyState st;
  skin(m, betas, Eigen::VectorXd(), pose, trans, &st);
  const RowMatrixXd J = shaped_joints(m, betas);
  const RowMatrixXd v = shaped_vertices(m, betas, Eigen::VectorXd());
  const auto G = test::reference_fk(J, pose);
  double worst = 0;
  for (int i = 0; i < V; ++i) {
    const int j = owner[i];
    // Rigid: rotate the vertex about its joint as the joint turns, then follow the joint.
    const Eigen::Vector3d want = G[j].topLeftCorner<3, 3>() * (v.row(i) - J.row(j)).transpose() +
                                 G[j].topRightCorner<3, 1>() + trans;
    worst = std::max(worst, (st.vertices.row(i).transpose() - want).norm());
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(BodyForward, SmoothSkinningMatchesIndependentLbs) {
  const BodyModel& m = standin_body();
  std::mt19937 rng(3);
  const Eigen::VectorXd betas = test::random_vector(&rng, 2, 1.0);
  const Eigen::VectorXd pose = test::random_vector(&rng, 165, 0.5);
  const Eigen::Vector3d trans(0.0, 1.0, 0.0);
  BodyState st;
  skin(m, betas, Eigen::VectorXd(), pose, trans, &st);
  const RowMatrixXd want =
      test::reference_lbs(shaped_vertices(m, betas, Eigen::VectorXd()), shaped_joints(m, betas),
                          Eigen::MatrixXd(), RowMatrixXd(m.weights), pose, trans);
  EXPECT_LT(max_abs(st.vertices - want), 1e-12);
}

TEST(BodyForward, ClipJointPositionsEqualPerFrameFk) {
  const BodyModel& m = standin_body();
  std::mt19937 rng(4);
  const int T = 40;
  RowMatrixXd poses(T, 165), trans(T, 3);
  for (int t = 0; t < T; ++t) {
    poses.row(t) = test::random_vector(&rng, 165, 0.6).transpose();
    trans.row(t) = test::random_vector(&rng, 3, 1.0).transpose();
  }
  const Eigen::VectorXd betas = test::random_vector(&rng, 2, 1.0);
  const RowMatrixXd out = joint_positions(m, betas, poses, trans);
  ASSERT_EQ(out.rows(), T);
  ASSERT_EQ(out.cols(), 165);
  for (int t = 0; t < T; ++t) {
    BodyState st;
    forward_kinematics(m, betas, poses.row(t).transpose(), trans.row(t).transpose(), &st);
    for (int j = 0; j < kJ; ++j) {
      EXPECT_EQ((out.block<1, 3>(t, 3 * j) - st.joints.row(j)).cwiseAbs().maxCoeff(), 0.0);
    }
  }
  // No translation given: the same clip about the model origin.
  const RowMatrixXd still = joint_positions(m, betas, poses, RowMatrixXd());
  EXPECT_LT(max_abs(out.leftCols<3>() - still.leftCols<3>() - trans), 1e-12);
  EXPECT_THROW(joint_positions(m, betas, poses, trans.topRows(3)), std::invalid_argument);
  EXPECT_THROW(joint_positions(m, betas, poses.leftCols(100), trans), std::invalid_argument);
}

TEST(BodyForward, ClipJointPositionsAreFast) {
  const BodyModel& m = standin_body();
  std::mt19937 rng(5);
  const int T = 3000;
  RowMatrixXd poses(T, 165), trans = RowMatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) poses.row(t) = test::random_vector(&rng, 165, 0.6).transpose();
  const auto t0 = std::chrono::steady_clock::now();
  const RowMatrixXd out = joint_positions(m, Eigen::VectorXd(), poses, trans);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[ measure  ] joint_positions: " << T << " frames in " << ms << " ms ("
            << 1000.0 * ms / T << " us/frame)\n";
  EXPECT_TRUE(out.allFinite());
  EXPECT_LT(ms / T, 0.2);  // generous: about 5 us/frame on one core here
}

TEST(BodyForward, RejectsWrongPoseSize) {
  BodyState st;
  EXPECT_THROW(forward_kinematics(standin_body(), Eigen::VectorXd(), Eigen::VectorXd::Zero(156),
                                  Eigen::Vector3d::Zero(), &st),
               std::invalid_argument);
}

}  // namespace
}  // namespace sh::body
