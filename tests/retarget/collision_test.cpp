// Self-collision by Embree ray parity on the tessellated collision geometry.
#include <gtest/gtest.h>

#include "sh/retarget/collision.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace {

// Two arms of two bodies each on a base; the tips carry spheres of radius 0.1 at +-0.5 m.
// A yaw of the first arm by `angle` swings its tip around to the other one.
sh::robot::RobotModel two_arms() {
  sh::robot::RobotModel m;
  m.name = "two_arms";
  auto body = [&](const std::string& name, int parent, Eigen::Vector3d pos) {
    sh::robot::Body b;
    b.name = name;
    b.parent = parent;
    b.pos = pos;
    b.mass = 1;
    m.bodies.push_back(b);
    return static_cast<int>(m.bodies.size()) - 1;
  };
  body("base", -1, {0, 0, 0});
  const int a1 = body("a1", 0, {0, 0, 0});
  const int a2 = body("a2", a1, {0.5, 0, 0});
  const int b1 = body("b1", 0, {0, 0, 0});
  const int b2 = body("b2", b1, {-0.5, 0, 0});
  sh::robot::Joint j;
  j.name = "yaw";
  j.body = a1;
  j.axis = Eigen::Vector3d::UnitZ();
  m.joints.push_back(j);
  m.bodies[a1].joint = 0;
  j.name = "fixed_yaw";
  j.body = b1;
  m.joints.push_back(j);
  m.bodies[b1].joint = 1;
  sh::robot::Geom g;
  g.type = sh::robot::GeomType::kSphere;
  g.size = Eigen::Vector3d(0.1, 0, 0);
  m.bodies[a2].geoms.push_back(g);
  m.bodies[b2].geoms.push_back(g);
  return m;
}

TEST(SelfCollision, FindsInterpenetratingSpheresOnly) {
  const auto m = two_arms();
  sh::retarget::SelfCollision sc(m);
  EXPECT_TRUE(sc.excluded().empty());  // a2 and b2 are 4 joints apart
  sh::robot::RobotData d = sh::robot::make_data(m);
  auto hits_at = [&](double angle) {
    Eigen::VectorXd q(2);
    q << angle, 0;
    sh::robot::forward_kinematics(m, Eigen::Vector3d::Zero(), sh::robot::Quat(1, 0, 0, 0), q, &d);
    return sc.check(d);
  };
  EXPECT_TRUE(hits_at(0.0).empty());
  // At a = pi - d the tip centres are sin(d / 2) m apart: 0.1 m at d = 0.2 (deep: radii sum
  // to 0.2), 0.05 m at d = 0.1, 0.3 m at d = 0.6 (apart).
  const auto deep = hits_at(M_PI - 0.2);
  ASSERT_EQ(deep.size(), 1u);
  EXPECT_EQ(deep[0], std::make_pair(2, 4));
  EXPECT_EQ(hits_at(M_PI - 0.1).size(), 1u);
  EXPECT_TRUE(hits_at(M_PI - 0.6).empty());
}

TEST(SelfCollision, G1StandingIsCleanAndAHandInTheTorsoIsFound) {
  const auto& g1 = sh::robot::g1_model();
  sh::retarget::SelfCollision sc(g1);
  EXPECT_GT(sc.num_triangles(), 500);
  // Parent/child and pelvis/torso (across the waist) are skipped.
  const auto& ex = sc.excluded();
  const int pelvis = g1.body_index("pelvis"), torso = g1.body_index("torso_link");
  EXPECT_NE(std::find(ex.begin(), ex.end(), std::make_pair(pelvis, torso)), ex.end());
  sh::robot::RobotData d = sh::robot::make_data(g1);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(29);
  sh::robot::forward_kinematics(g1, g1.base_pos0, g1.base_quat0, q, &d);
  EXPECT_TRUE(sc.check(d).empty());
  // Left arm swung across the chest: shoulder roll inwards, elbow bent, forearm into the torso.
  q[g1.joint_index("left_shoulder_pitch_joint")] = -0.9;
  q[g1.joint_index("left_shoulder_roll_joint")] = -0.6;
  q[g1.joint_index("left_shoulder_yaw_joint")] = -1.2;
  q[g1.joint_index("left_elbow_joint")] = 0.3;
  sh::robot::forward_kinematics(g1, g1.base_pos0, g1.base_quat0, q, &d);
  const auto hits = sc.check(d);
  bool arm_torso = false;
  for (const auto& [a, b] : hits) {
    const std::string na = g1.bodies[a].name, nb = g1.bodies[b].name;
    if ((na == "torso_link" && nb.rfind("left_", 0) == 0) || (nb == "torso_link" && na.rfind("left_", 0) == 0)) arm_torso = true;
  }
  EXPECT_TRUE(arm_torso) << hits.size() << " pairs";
}

}  // namespace
