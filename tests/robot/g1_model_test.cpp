// The built-in G1 on its own (no shared data needed): structure, limits, masses, the IsaacLab
// map, load_robot names, and FK at the zero pose against MuJoCo 2.2.2's figures recorded in
// robot-side.md 2.1 ("World positions at qpos0").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include <Eigen/Eigenvalues>

#include "sh/core/error.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/load.h"

namespace sh::robot {
namespace {

TEST(robot_g1_model, StructureAndHardwareOrder) {
  const RobotModel& m = g1_model();
  EXPECT_EQ(m.name, "g1");
  EXPECT_EQ(m.source, "built-in");
  ASSERT_EQ(m.nq(), kG1NumJoints);
  EXPECT_EQ(m.nv(), 35);
  ASSERT_EQ(m.nbody(), 32);
  EXPECT_EQ(m.bodies[0].name, "pelvis");
  EXPECT_EQ(m.bodies[0].parent, -1);
  EXPECT_EQ(m.bodies[0].joint, -1);
  EXPECT_NEAR((m.base_pos0 - Eigen::Vector3d(0, 0, 0.793)).norm(), 0.0, 1e-15);
  for (int j = 0; j < m.nq(); ++j) {
    EXPECT_EQ(m.joints[j].name, kG1JointNames[j]);
    EXPECT_EQ(m.joint_index(kG1JointNames[j]), j);
    EXPECT_EQ(m.bodies[m.joints[j].body].joint, j);
    EXPECT_NEAR(m.joints[j].axis.norm(), 1.0, 1e-15);
  }
  EXPECT_EQ(std::string(kG1JointNames[0]), "left_hip_pitch_joint");
  EXPECT_EQ(std::string(kG1JointNames[12]), "waist_yaw_joint");
  EXPECT_EQ(std::string(kG1JointNames[28]), "right_wrist_yaw_joint");
  for (int b = 1; b < m.nbody(); ++b) {
    EXPECT_GE(m.bodies[b].parent, 0);
    EXPECT_LT(m.bodies[b].parent, b);  // parents first
  }
  // GMR's toe frames, welded to the ankle roll links.
  for (const char* side : {"left", "right"}) {
    const int toe = m.body_index(std::string(side) + "_toe_link");
    ASSERT_GE(toe, 30);
    EXPECT_EQ(m.bodies[toe].parent, m.body_index(std::string(side) + "_ankle_roll_link"));
    EXPECT_EQ(m.bodies[toe].joint, -1);
    EXPECT_NEAR((m.bodies[toe].pos - Eigen::Vector3d(0.1, 0, -0.02)).norm(), 0.0, 1e-15);
    EXPECT_EQ(m.bodies[toe].mass, 0.0);
  }
  ASSERT_EQ(m.sites.size(), 2u);
  EXPECT_EQ(m.site_index("imu_in_pelvis"), 0);
  EXPECT_EQ(m.site_index("imu_in_torso"), 1);
  EXPECT_EQ(m.sites[0].body, 0);
  EXPECT_EQ(m.sites[1].body, m.body_index("torso_link"));
  EXPECT_NEAR((m.sites[0].pos - Eigen::Vector3d(0.04525, 0, -0.08339)).norm(), 0.0, 1e-15);
  EXPECT_EQ(m.body_index("no_such_body"), -1);
  EXPECT_EQ(m.joint_index("no_such_joint"), -1);
  EXPECT_EQ(m.site_index("no_such_site"), -1);
}

TEST(robot_g1_model, LimitsFromTheOfficialFiles) {
  const RobotModel& m = g1_model();
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  const Eigen::VectorXd vel = m.velocity_limits(), eff = m.effort_limits();
  ASSERT_EQ(lo.size(), 29);
  for (int j = 0; j < 29; ++j) {
    EXPECT_TRUE(m.joints[j].limited());
    EXPECT_LT(lo[j], hi[j]);
    EXPECT_TRUE(std::isfinite(vel[j]) && vel[j] > 0);
    EXPECT_TRUE(std::isfinite(eff[j]) && eff[j] > 0);
    EXPECT_GT(m.joints[j].armature, 0.0);
  }
  // robot-side.md 2.1 rows (rev_1_0).
  const int knee = m.joint_index("left_knee_joint");
  EXPECT_DOUBLE_EQ(lo[knee], -0.087267);
  EXPECT_DOUBLE_EQ(hi[knee], 2.8798);
  EXPECT_DOUBLE_EQ(vel[knee], 20.0);
  EXPECT_DOUBLE_EQ(eff[knee], 139.0);
  const int rroll = m.joint_index("right_hip_roll_joint");
  EXPECT_DOUBLE_EQ(lo[rroll], -2.9671);
  EXPECT_DOUBLE_EQ(hi[rroll], 0.5236);
  const int wpitch = m.joint_index("left_wrist_pitch_joint");
  EXPECT_DOUBLE_EQ(vel[wpitch], 22.0);
  EXPECT_DOUBLE_EQ(eff[wpitch], 5.0);
  EXPECT_DOUBLE_EQ(eff[m.joint_index("left_ankle_pitch_joint")], 50.0);  // MJCF actuatorfrcrange
  EXPECT_DOUBLE_EQ(vel[m.joint_index("waist_yaw_joint")], 32.0);
  // Armatures by motor class (robot-side.md 3.2).
  EXPECT_DOUBLE_EQ(m.joints[knee].armature, 0.025101925);
  EXPECT_DOUBLE_EQ(m.joints[m.joint_index("waist_yaw_joint")].armature, 0.010177520);
  EXPECT_DOUBLE_EQ(m.joints[m.joint_index("left_ankle_roll_joint")].armature, 0.00721945);
  EXPECT_DOUBLE_EQ(m.joints[m.joint_index("right_elbow_joint")].armature, 0.003609725);
  EXPECT_DOUBLE_EQ(m.joints[m.joint_index("right_wrist_yaw_joint")].armature, 0.00425);
}

TEST(robot_g1_model, MassesAndInertias) {
  const RobotModel& m = g1_model();
  // robot-side.md: "URDF total 33.34 kg (MJCF unitree_ros 33.34)".
  EXPECT_NEAR(m.total_mass(), 33.34, 0.005);
  EXPECT_DOUBLE_EQ(m.bodies[0].mass, 3.813);
  EXPECT_DOUBLE_EQ(m.bodies[m.body_index("torso_link")].mass, 7.818);
  EXPECT_DOUBLE_EQ(m.bodies[m.body_index("left_wrist_yaw_link")].mass, 0.254576);
  for (const Body& b : m.bodies) {
    SCOPED_TRACE(b.name);
    EXPECT_NEAR((b.inertia - b.inertia.transpose()).norm(), 0.0, 1e-18);
    if (b.mass == 0) continue;
    // Positive definite and obeying the triangle inequality (a physical inertia).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(b.inertia);
    const Eigen::Vector3d ev = es.eigenvalues();
    EXPECT_GT(ev.minCoeff(), 0.0);
    EXPECT_LE(ev[2], ev[0] + ev[1] + 1e-12);
  }
  // pelvis: diaginertia (0.010549 0.0093089 0.0079184) turned by a tiny quat; trace kept.
  EXPECT_NEAR(m.bodies[0].inertia.trace(), 0.010549 + 0.0093089 + 0.0079184, 1e-12);
}

TEST(robot_g1_model, CollisionGeometryAndVisuals) {
  const RobotModel& m = g1_model();
  int capsules = 0, boxes = 0, spheres = 0, cylinders = 0;
  for (int b = 0; b < 30; ++b) {
    const Body& body = m.bodies[b];
    SCOPED_TRACE(body.name);
    EXPECT_FALSE(body.visuals.empty());
    for (const Visual& v : body.visuals) {
      EXPECT_FALSE(v.mesh.empty());
      EXPECT_NE(v.file.find(".STL"), std::string::npos);
      EXPECT_EQ(v.file.find('/'), std::string::npos);  // bare file names in the built-in model
    }
    for (const Geom& g : body.geoms) {
      EXPECT_NEAR(g.quat.norm(), 1.0, 1e-12);
      EXPECT_TRUE((g.size.array() >= 0).all());
      EXPECT_GT(g.size[0], 0.0);
      EXPECT_LT(g.size.maxCoeff(), 0.2);  // no link is bigger than the torso
      switch (g.type) {
        case GeomType::kCapsule: ++capsules; break;
        case GeomType::kBox: ++boxes; break;
        case GeomType::kSphere: ++spheres; break;
        case GeomType::kCylinder: ++cylinders; break;
      }
    }
  }
  EXPECT_GT(capsules, 10);
  EXPECT_GT(boxes, 4);
  EXPECT_EQ(cylinders, 4);  // the MJCF's shoulder colliders
  EXPECT_GE(spheres, 8);    // the MJCF's foot contact spheres (+ fits)
  // Every link that moves has geometry, and the hands (rubber hand on wrist_yaw) do too.
  for (int j = 0; j < m.nq(); ++j) {
    const Body& b = m.bodies[m.joints[j].body];
    if (b.name.find("waist") != std::string::npos) continue;  // tiny links inside the trunk
    EXPECT_FALSE(b.geoms.empty()) << b.name;
  }
  EXPECT_GE(m.bodies[m.body_index("left_wrist_yaw_link")].geoms.size(), 2u);
  // The foot box: flat sole at the ankle roll frame's -0.035 m, i.e. the floor at the zero pose.
  RobotData d = make_data(m);
  forward_kinematics(m, m.base_pos0, m.base_quat0, Eigen::VectorXd::Zero(29), &d);
  const int foot = m.body_index("left_ankle_roll_link");
  const Geom* box = nullptr;
  for (const Geom& g : m.bodies[foot].geoms) {
    if (g.type == GeomType::kBox) box = &g;
  }
  ASSERT_NE(box, nullptr);
  const double sole = d.xpos[foot].z() + box->pos.z() - box->size.z();
  EXPECT_NEAR(sole, 0.0, 0.01);
  EXPECT_GT(box->size.x(), 0.08);  // a real foot length (~0.2 m)
}

TEST(robot_g1_model, IsaacLabMapIsAPermutationAndRoundTrips) {
  const RobotModel& m = g1_model();
  ASSERT_EQ(m.isaaclab_index.size(), 29u);
  std::set<int> seen(kG1HardwareToIsaacLab.begin(), kG1HardwareToIsaacLab.end());
  EXPECT_EQ(seen.size(), 29u);
  EXPECT_EQ(*seen.begin(), 0);
  EXPECT_EQ(*seen.rbegin(), 28);
  for (int h = 0; h < 29; ++h) {
    EXPECT_EQ(kG1IsaacLabToHardware[kG1HardwareToIsaacLab[h]], h);
    EXPECT_EQ(m.isaaclab_index[h], kG1HardwareToIsaacLab[h]);
  }
  // SONIC's policy_parameters.hpp tables as quoted in robot-side.md 3.2.
  const std::array<int, 29> isaaclab_to_mujoco = {0, 3, 6, 9, 13, 17, 1, 4, 7, 10, 14, 18, 2, 5, 8,
                                                  11, 15, 19, 21, 23, 25, 27, 12, 16, 20, 22, 24, 26, 28};
  const std::array<int, 29> mujoco_to_isaaclab = {0, 6, 12, 1, 7, 13, 2, 8, 14, 3, 9, 15, 22, 4, 10,
                                                  16, 23, 5, 11, 17, 24, 18, 25, 19, 26, 20, 27, 21, 28};
  EXPECT_EQ(kG1HardwareToIsaacLab, isaaclab_to_mujoco);
  EXPECT_EQ(kG1IsaacLabToHardware, mujoco_to_isaaclab);
  // IsaacLab order starts L hip pitch, R hip pitch, waist yaw.
  Eigen::VectorXd q(29);
  for (int h = 0; h < 29; ++h) q[h] = 100 + h;
  const Eigen::VectorXd qi = to_isaaclab(m, q);
  EXPECT_EQ(qi[0], 100 + m.joint_index("left_hip_pitch_joint"));
  EXPECT_EQ(qi[1], 100 + m.joint_index("right_hip_pitch_joint"));
  EXPECT_EQ(qi[2], 100 + m.joint_index("waist_yaw_joint"));
  EXPECT_EQ(qi[28], 100 + m.joint_index("right_wrist_yaw_joint"));
  EXPECT_EQ(from_isaaclab(m, qi), q);
  EXPECT_THROW(to_isaaclab(m, Eigen::VectorXd::Zero(28)), std::invalid_argument);
  RobotModel other = m;
  other.isaaclab_index.clear();
  EXPECT_THROW(to_isaaclab(other, q), std::invalid_argument);
  EXPECT_THROW(from_isaaclab(other, q), std::invalid_argument);
}

TEST(robot_g1_model, LoadRobotByName) {
  for (const char* name : {"g1", "G1", "unitree_g1", "g1_29dof"}) {
    const RobotModel m = load_robot(name);
    EXPECT_EQ(m.nq(), 29) << name;
    EXPECT_EQ(m.source, "built-in");
  }
  try {
    load_robot("h1");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), "h1");
    EXPECT_NE(e.problem().find("unknown robot"), std::string::npos);
    EXPECT_NE(e.problem().find("g1"), std::string::npos);  // lists the known names
  }
  // A path with a robot extension that does not exist: the loader's error, naming the file.
  try {
    load_robot("/nonexistent/robot.urdf");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), "/nonexistent/robot.urdf");
  }
  EXPECT_THROW(load_robot("/nonexistent/robot.xml"), Error);
}

// MuJoCo 2.2.2's world positions at qpos0 (pelvis at z 0.793), robot-side.md 2.1, 4 digits.
TEST(robot_g1_model, ZeroPoseMatchesMujocosRecordedFigures) {
  const RobotModel& m = g1_model();
  RobotData d = make_data(m);
  forward_kinematics(m, m.base_pos0, m.base_quat0, Eigen::VectorXd::Zero(29), &d);
  struct Row {
    const char* body;
    double x, y, z;
  };
  const Row rows[] = {
      {"left_hip_pitch_link", 0, 0.0645, 0.6903},     {"left_hip_roll_link", 0, 0.1165, 0.6598},
      {"left_hip_yaw_link", 0.0462, 0.1165, 0.5420},  {"left_knee_link", 0, 0.1186, 0.3537},
      {"left_ankle_pitch_link", 0, 0.1185, 0.0537},   {"left_ankle_roll_link", 0, 0.1185, 0.0361},
      {"left_toe_link", 0.1, 0.1185, 0.0161},         {"torso_link", -0.0040, 0, 0.8370},
      {"left_shoulder_pitch_link", 0, 0.1002, 1.0848}, {"left_shoulder_roll_link", 0, 0.1406, 1.0820},
      {"left_shoulder_yaw_link", 0, 0.1468, 0.9788},  {"left_elbow_link", 0.0158, 0.1468, 0.8982},
      {"left_wrist_roll_link", 0.1158, 0.1487, 0.8882}, {"left_wrist_yaw_link", 0.1998, 0.1487, 0.8882},
  };
  for (const Row& r : rows) {
    for (int side = 0; side < 2; ++side) {
      std::string name = r.body;
      double y = r.y;
      if (side == 1) {
        if (name.rfind("left_", 0) != 0) continue;
        name = "right_" + name.substr(5);
        y = -y;
      }
      const int b = m.body_index(name);
      ASSERT_GE(b, 0) << name;
      EXPECT_NEAR(d.xpos[b].x(), r.x, 6e-5) << name;
      EXPECT_NEAR(d.xpos[b].y(), y, 6e-5) << name;
      EXPECT_NEAR(d.xpos[b].z(), r.z, 6e-5) << name;
    }
  }
}

}  // namespace
}  // namespace sh::robot
