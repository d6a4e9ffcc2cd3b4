// The human side: FK of the body joints, the one Y-up -> Z-up conversion, GMR's scaling and
// offsets.
#include <random>

#include <gtest/gtest.h>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/motion/rotation.h"
#include "sh/retarget/human.h"

namespace {

using sh::retarget::input_rotation;

Eigen::VectorXd random_pose(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  Eigen::VectorXd p(165);
  for (int i = 0; i < 165; ++i) p[i] = u(rng);
  return p;
}

TEST(HumanTargets, InputRotationMapsSmplxAxesOntoTheRobots) {
  const Eigen::Matrix3d C = input_rotation(true);
  // SMPL-X: +Y up, facing +Z, +X the body's left. Robot: +Z up, facing +X, +Y left.
  EXPECT_LE((C * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LE((C * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LE((C * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_NEAR(C.determinant(), 1.0, 1e-15);
  // GMR's own convention (AMASS): Rx(+90) only; up is still up, the speaker faces -Y.
  const Eigen::Matrix3d R = input_rotation(false);
  EXPECT_LE((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LE((R * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(HumanTargets, FkMatchesTheBodyModel) {
  const auto& body = sh::body::standin_body();
  const auto config = sh::retarget::load_config();
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(10);
  betas[0] = 0.7;
  betas[1] = -0.3;
  const sh::retarget::HumanTargets ht(body, betas, config);
  const Eigen::Matrix3d C = input_rotation(true);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Eigen::VectorXd pose = random_pose(seed);
    const Eigen::Vector3d trans(0.3, 1.1, -0.4);
    sh::body::BodyState st;
    sh::body::forward_kinematics(body, betas, pose, trans, &st);
    std::vector<Eigen::Vector3d> p;
    std::vector<Eigen::Matrix3d> R;
    ht.joints_z_up(pose.data(), trans, &p, &R);
    for (const auto& m : config.match) {
      const int j = m.human;
      EXPECT_LE((p[j] - C * st.joints.row(j).transpose()).norm(), 1e-12) << m.human_joint;
      EXPECT_LE((R[j] - C * st.global_rot[j]).norm(), 1e-12) << m.human_joint;
    }
  }
}

TEST(HumanTargets, ScalesAboutTheOriginAndTheRootThenOffsets) {
  const auto& body = sh::body::standin_body();
  const auto config = sh::retarget::load_config();
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(2);
  betas[0] = 1.0;  // GMR: h = 1.66 + 0.1 = 1.76 m
  const sh::retarget::HumanTargets ht(body, betas, config);
  EXPECT_NEAR(ht.height(), 1.76, 1e-12);
  EXPECT_NEAR(ht.ratio(), 1.76 / 1.8, 1e-12);
  const Eigen::VectorXd pose = random_pose(11);
  const Eigen::Vector3d trans(0.5, 1.2, 0.25);
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Matrix3d> R;
  ht.joints_z_up(pose.data(), trans, &p, &R);
  sh::retarget::TargetFrame t;
  ht.compute(pose.data(), trans, &t);
  ASSERT_EQ(t.pos.size(), config.match.size());
  const double r = 1.76 / 1.8;
  const Eigen::Vector3d root = p[0];
  for (size_t i = 0; i < config.match.size(); ++i) {
    const auto& m = config.match[i];
    const Eigen::Matrix3d Rt = R[m.human] * sh::motion::quat_to_matrix(m.rot_offset);
    const Eigen::Vector3d base = m.human == 0 ? Eigen::Vector3d(m.scale * r * root)
                                              : Eigen::Vector3d(m.scale * r * (p[m.human] - root) + 0.9 * r * root);
    EXPECT_LE((t.pos[i] - (base + Rt * m.pos_offset)).norm(), 1e-12) << m.robot_body;
    EXPECT_LE((t.rot[i] - Rt).norm(), 1e-12) << m.robot_body;
  }
  // The toe offset (+-2 cm along the offset frame's y) is applied: the quirk decided in favour
  // of one offset set, GMR's table 1, used by both stages.
  for (size_t i = 0; i < config.match.size(); ++i) {
    if (config.match[i].robot_body == "left_toe_link") {
      const Eigen::Vector3d no_offset = 0.9 * r * (p[10] - root) + 0.9 * r * root;
      EXPECT_NEAR((t.pos[i] - no_offset).norm(), 0.02, 1e-12);
    }
  }
  // A height override replaces the heuristic.
  auto c2 = sh::retarget::load_config({}, {"human_height.override=1.5"});
  EXPECT_NEAR(sh::retarget::HumanTargets(body, betas, c2).ratio(), 1.5 / 1.8, 1e-12);
}

}  // namespace
