// The MJCF and URDF readers on small files written here (no shared data needed): the features
// load.h lists, checked against MuJoCo 2.2.2 compiling the very same text, and every kind of
// bad input refused with an sh::Error that names the file and the element.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>

#include <Eigen/Geometry>

#include "robot_test_util.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/load.h"
#include "sh/testing/testing.h"

namespace sh::robot {
namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& name, const std::string& text) {
  static const fs::path dir = sh::testing::temp_dir("robot_loader");
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

// An sh::Error whose path is the file and whose problem contains `want`.
void expect_error(const std::function<void()>& f, const fs::path& file, const std::string& want) {
  try {
    f();
    ADD_FAILURE() << "no error for " << file << " (wanted: " << want << ")";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), file.string()) << e.what();
    EXPECT_NE(e.problem().find(want), std::string::npos) << e.what();
  }
}

// FK and body Jacobians of `model` against MuJoCo on `mj` (bodies by name), 50 random configs.
double max_error_vs_mujoco(const RobotModel& model, testing::MujocoModel* mj) {
  const std::vector<int> cols = testing::dof_map(model, *mj);
  RobotData d = make_data(model);
  Eigen::MatrixXd J(6, model.nv());
  std::vector<double> jp(3 * mj->m->nv), jr(3 * mj->m->nv);
  std::mt19937 rng(3);
  double err = 0;
  int compared = 0;
  for (int it = 0; it < 50; ++it) {
    const testing::Config cfg = testing::random_config(model, &rng);
    testing::mujoco_set(model, cfg, mj);
    forward_kinematics(model, cfg.base_pos, cfg.base_quat, cfg.q, &d);
    for (int b = 0; b < model.nbody(); ++b) {
      const int mb = mj_name2id(mj->m, mjOBJ_BODY, model.bodies[b].name.c_str());
      if (mb < 0) continue;
      ++compared;
      for (int k = 0; k < 3; ++k) err = std::max(err, std::abs(d.xpos[b][k] - mj->d->xpos[3 * mb + k]));
      for (int k = 0; k < 9; ++k) {
        err = std::max(err, std::abs(d.xmat[b](k / 3, k % 3) - mj->d->xmat[9 * mb + k]));
      }
      body_jacobian(model, d, b, J);
      mj_jacBody(mj->m, mj->d, jp.data(), jr.data(), mb);
      err = std::max(err, testing::jac_error(J.topRows(3), cols, jp.data(), mj->m->nv));
      err = std::max(err, testing::jac_error(J.bottomRows(3), cols, jr.data(), mj->m->nv));
    }
  }
  EXPECT_EQ(compared, 50 * model.nbody());
  return err;
}

// Degrees (the MJCF default), euler / axisangle / xyaxes / zaxis, nested defaults and
// childclass, a hinge off the body origin, fromto capsules, full and rotated inertias, sites,
// mesh visuals, and actuatorfrcrange.
const char* kMjcf = R"(<mujoco model="toy">
  <compiler eulerseq="zyx" meshdir="parts"/>
  <default>
    <joint axis="0 1 0" range="-90 90"/>
    <geom type="capsule" size="0.02"/>
    <default class="arm">
      <joint damping="2" armature="0.1" axis="1 0 0"/>
    </default>
  </default>
  <asset>
    <mesh name="shell" file="shell.stl"/>
    <mesh file="hand.stl"/>
  </asset>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="base" pos="0 0 1" euler="10 20 30">
      <freejoint name="root"/>
      <inertial pos="0 0 0.1" mass="2" diaginertia="0.2 0.25 0.3" quat="0.9 0.1 0.2 0.3"/>
      <geom type="mesh" mesh="shell"/>
      <geom type="mesh" mesh="shell"/>
      <site name="imu" pos="0.1 0 0" axisangle="0 0 1 45"/>
      <body name="upper" pos="0.1 0.2 0.3" axisangle="1 1 0 30" childclass="arm">
        <joint name="shoulder" pos="0.05 0 0.02" actuatorfrcrange="-12 10" actuatorfrclimited="true"/>
        <inertial pos="0.1 0 0" mass="0.5" fullinertia="0.02 0.025 0.03 0.001 0.002 0.003"/>
        <geom fromto="0 0 0 0.3 0 0.1"/>
        <body name="lower" pos="0.3 0 0.1" xyaxes="0 1 0 -1 0 0">
          <joint name="elbow" class="main" range="0 150"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="0.001 0.001 0.001"/>
          <geom type="box" size="0.05 0.02 0.01" pos="0.1 0 0"/>
          <body name="hand" pos="0.2 0 0" zaxis="0 1 1">
            <joint name="wrist" type="hinge" axis="0 0 1" limited="false"/>
            <geom type="mesh" mesh="hand" pos="0.01 0 0"/>
            <geom type="sphere" size="0.03"/>
            <geom type="cylinder" size="0.01 0.04"/>
          </body>
        </body>
      </body>
      <body name="tail" pos="-0.2 0 0" quat="0 0 0 1">
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
      </body>
    </body>
  </worldbody>
</mujoco>
)";

TEST(robot_load_mjcf, ReadsTheDocumentedSubsetAsMujocoCompilesIt) {
  const fs::path p = write("toy.xml", kMjcf);
  const RobotModel m = load_mjcf(p);
  EXPECT_EQ(m.name, "toy");
  EXPECT_EQ(m.source, p.string());
  ASSERT_EQ(m.nbody(), 5);
  ASSERT_EQ(m.nq(), 3);
  EXPECT_EQ(m.bodies[0].name, "base");
  EXPECT_EQ(m.bodies[4].name, "tail");
  EXPECT_EQ(m.bodies[4].parent, 0);
  EXPECT_TRUE(m.isaaclab_index.empty());
  EXPECT_NEAR((m.base_pos0 - Eigen::Vector3d(0, 0, 1)).norm(), 0, 1e-15);
  EXPECT_EQ(m.bodies[0].pos, Eigen::Vector3d::Zero());  // the root's pose is the base pose
  // Defaults: "arm" (childclass of upper) overrides the axis and adds damping / armature.
  const Joint& sh = m.joints[0];
  EXPECT_EQ(sh.name, "shoulder");
  EXPECT_EQ(sh.axis, Eigen::Vector3d::UnitX());
  EXPECT_DOUBLE_EQ(sh.damping, 2.0);
  EXPECT_DOUBLE_EQ(sh.armature, 0.1);
  EXPECT_NEAR(sh.lower, -M_PI / 2, 1e-15);  // degrees
  EXPECT_NEAR(sh.upper, M_PI / 2, 1e-15);
  EXPECT_DOUBLE_EQ(sh.effort_limit, 12.0);
  EXPECT_NEAR((sh.anchor - Eigen::Vector3d(0.05, 0, 0.02)).norm(), 0, 1e-15);
  // class="main" picks the top defaults back inside the childclass.
  const Joint& el = m.joints[1];
  EXPECT_EQ(el.axis, Eigen::Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(el.damping, 0.0);
  EXPECT_NEAR(el.upper, 150 * M_PI / 180, 1e-15);
  EXPECT_TRUE(std::isinf(el.effort_limit));
  EXPECT_FALSE(m.joints[2].limited());  // limited="false" despite the default range
  // Inertias: fullinertia as given; diaginertia turned by its quat.
  EXPECT_DOUBLE_EQ(m.bodies[1].inertia(0, 1), 0.001);
  EXPECT_DOUBLE_EQ(m.bodies[1].inertia(1, 2), 0.003);
  EXPECT_NEAR(m.bodies[0].inertia.trace(), 0.75, 1e-15);
  EXPECT_GT(std::abs(m.bodies[0].inertia(0, 1)), 1e-3);
  EXPECT_NEAR(m.total_mass(), 2.85, 1e-15);
  // Geometry: fromto capsule, box, sphere, cylinder; meshes as visuals (the duplicate once).
  ASSERT_EQ(m.bodies[1].geoms.size(), 1u);
  const Geom& cap = m.bodies[1].geoms[0];
  EXPECT_EQ(cap.type, GeomType::kCapsule);
  EXPECT_NEAR((cap.pos - Eigen::Vector3d(0.15, 0, 0.05)).norm(), 0, 1e-15);
  EXPECT_NEAR(cap.size[1], std::sqrt(0.1) / 2, 1e-15);
  ASSERT_EQ(m.bodies[3].geoms.size(), 2u);
  EXPECT_EQ(m.bodies[3].geoms[0].type, GeomType::kSphere);
  EXPECT_EQ(m.bodies[3].geoms[1].type, GeomType::kCylinder);
  EXPECT_EQ(m.bodies[2].geoms[0].type, GeomType::kBox);
  EXPECT_TRUE(m.bodies[0].geoms.empty());  // a plane in the worldbody and meshes only
  ASSERT_EQ(m.bodies[0].visuals.size(), 1u);
  EXPECT_EQ(m.bodies[0].visuals[0].mesh, "shell");
  EXPECT_EQ(fs::path(m.bodies[0].visuals[0].file), p.parent_path() / "parts" / "shell.stl");
  ASSERT_EQ(m.bodies[3].visuals.size(), 1u);
  EXPECT_EQ(m.bodies[3].visuals[0].mesh, "hand");  // named after the file
  ASSERT_EQ(m.sites.size(), 1u);
  EXPECT_EQ(m.sites[0].name, "imu");
  EXPECT_NEAR(m.sites[0].quat[0], std::cos(M_PI / 8), 1e-15);

  // MuJoCo 2.2.2 compiling the same text (meshes dropped: no files) gives the same FK.
  std::string text = kMjcf;
  for (const char* drop : {R"(      <geom type="mesh" mesh="shell"/>
)", R"(      <geom type="mesh" mesh="shell"/>
)", R"(            <geom type="mesh" mesh="hand" pos="0.01 0 0"/>
)", R"(    <mesh name="shell" file="shell.stl"/>
)", R"(    <mesh file="hand.stl"/>
)"}) {
    const size_t at = text.find(drop);
    ASSERT_NE(at, std::string::npos);
    text.erase(at, std::string(drop).size());
  }
  auto mj = testing::load_mujoco_text(adapt_mjcf_for_mujoco222(text), "toy.xml");
  EXPECT_NEAR(mj->m->jnt_range[2], -M_PI / 2, 1e-12);  // MuJoCo agrees on the units
  const double err = max_error_vs_mujoco(m, mj.get());
  std::printf("toy MJCF vs MuJoCo: max error %.3g\n", err);
  EXPECT_LT(err, 1e-12);
}

TEST(robot_load_mjcf, RadiansAndIntrinsicEuler) {
  const fs::path p = write("rad.xml", R"(<mujoco><compiler angle="radian"/><worldbody>
    <body name="a"><body name="b" euler="0.5 0 1"><joint name="j" range="-1 2"/></body></body>
    </worldbody></mujoco>)");
  const RobotModel m = load_mjcf(p);
  EXPECT_EQ(m.name, "rad");  // no model=: the file stem
  EXPECT_DOUBLE_EQ(m.joints[0].lower, -1.0);
  EXPECT_DOUBLE_EQ(m.joints[0].upper, 2.0);
  EXPECT_EQ(m.joints[0].axis, Eigen::Vector3d::UnitZ());  // MuJoCo's default hinge axis
  // eulerseq "xyz" (lower case): x first, then y and z about the rotated axes.
  const Eigen::Quaterniond want = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                                  Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  const Quat q = m.bodies[1].quat;
  EXPECT_NEAR(std::abs(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).dot(want)), 1.0, 1e-15);
}

TEST(robot_load_mjcf, AutolimitsFalseNeedsLimitedTrue) {
  const fs::path p = write("nolimits.xml", R"(<mujoco><compiler angle="radian" autolimits="false"/>
    <worldbody><body name="a"><body name="b"><joint name="j1" range="-1 1"/>
    <body name="c"><joint name="j2" range="-1 1" limited="true"/></body></body></body>
    </worldbody></mujoco>)");
  const RobotModel m = load_mjcf(p);
  EXPECT_FALSE(m.joints[0].limited());
  EXPECT_TRUE(m.joints[1].limited());
  EXPECT_DOUBLE_EQ(m.joints[1].upper, 1.0);
  const fs::path bad = write("badlimits.xml", R"(<mujoco><compiler autolimits="maybe"/>
    <worldbody><body name="a"/></worldbody></mujoco>)");
  expect_error([&] { load_mjcf(bad); }, bad, "autolimits=\"maybe\"");
}

const char* kUrdf = R"(<robot name="toy_urdf">
  <link name="base">
    <inertial><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><mass value="2"/>
      <inertia ixx="0.2" iyy="0.25" izz="0.3" ixy="0.01" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><mesh filename="package://toy/meshes/base.STL"/></geometry></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0.5"/><geometry><box size="0.2 0.1 0.4"/></geometry></collision>
  </link>
  <link name="upper">
    <inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
    <collision><geometry><mesh filename="meshes/upper.STL"/></geometry></collision>
  </link>
  <link name="camera"/>
  <link name="lower">
    <inertial><mass value="0.25"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="other_arm">
    <inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 1.0"/><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 1"/><limit lower="-1" upper="1.5" effort="20" velocity="3"/>
    <dynamics damping="0.7"/>
  </joint>
  <joint name="cam_mount" type="fixed">
    <origin xyz="0 0 0.5" rpy="0 0.8 0"/><parent link="base"/><child link="camera"/>
  </joint>
  <joint name="elbow" type="continuous">
    <origin xyz="0.3 0 0" rpy="0 0 0"/><parent link="upper"/><child link="lower"/>
  </joint>
  <joint name="other" type="revolute">
    <origin xyz="-0.1 0 0.2"/><parent link="base"/><child link="other_arm"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0"/>
  </joint>
</robot>
)";

TEST(robot_load_urdf, ReadsTheDocumentedSubsetAsMujocoCompilesIt) {
  const fs::path p = write("toy.urdf", kUrdf);
  const RobotModel m = load_urdf(p);
  EXPECT_EQ(m.name, "toy_urdf");
  ASSERT_EQ(m.nbody(), 5);
  // Depth first in joint file order: base, upper, lower, camera, other_arm.
  EXPECT_EQ(m.bodies[1].name, "upper");
  EXPECT_EQ(m.bodies[2].name, "lower");
  EXPECT_EQ(m.bodies[3].name, "camera");
  EXPECT_EQ(m.bodies[4].name, "other_arm");
  EXPECT_EQ(m.bodies[3].joint, -1);  // fixed: welded
  ASSERT_EQ(m.nq(), 3);
  EXPECT_EQ(m.joints[0].name, "shoulder");
  EXPECT_EQ(m.joints[1].name, "elbow");
  EXPECT_EQ(m.joints[2].name, "other");
  EXPECT_NEAR((m.joints[0].axis - Eigen::Vector3d(0, 1, 1).normalized()).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(m.joints[0].lower, -1.0);
  EXPECT_DOUBLE_EQ(m.joints[0].velocity_limit, 3.0);
  EXPECT_DOUBLE_EQ(m.joints[0].effort_limit, 20.0);
  EXPECT_DOUBLE_EQ(m.joints[0].damping, 0.7);
  EXPECT_FALSE(m.joints[1].limited());             // continuous
  EXPECT_EQ(m.joints[1].axis, Eigen::Vector3d::UnitX());  // the URDF default axis
  EXPECT_TRUE(std::isinf(m.joints[2].velocity_limit));    // 0 means unknown
  EXPECT_NEAR(m.total_mass(), 3.05, 1e-15);
  // Inertia rotated from the inertial frame into the link frame (trace kept).
  EXPECT_NEAR(m.bodies[0].inertia.trace(), 0.75, 1e-15);
  EXPECT_NEAR((m.bodies[0].com - Eigen::Vector3d(0, 0, 0.1)).norm(), 0, 1e-15);
  // Collision primitives (full sizes halved), mesh colliders skipped, mesh visuals kept.
  ASSERT_EQ(m.bodies[0].geoms.size(), 1u);
  EXPECT_EQ(m.bodies[0].geoms[0].type, GeomType::kBox);
  EXPECT_NEAR((m.bodies[0].geoms[0].size - Eigen::Vector3d(0.1, 0.05, 0.2)).norm(), 0, 1e-15);
  ASSERT_EQ(m.bodies[1].geoms.size(), 1u);
  EXPECT_EQ(m.bodies[1].geoms[0].type, GeomType::kCylinder);
  EXPECT_DOUBLE_EQ(m.bodies[1].geoms[0].size[1], 0.15);
  EXPECT_EQ(m.bodies[2].geoms[0].type, GeomType::kSphere);
  ASSERT_EQ(m.bodies[0].visuals.size(), 1u);
  EXPECT_EQ(m.bodies[0].visuals[0].mesh, "base");
  EXPECT_EQ(fs::path(m.bodies[0].visuals[0].file), p.parent_path() / "meshes" / "base.STL");

  // MuJoCo's URDF reader on the same robot with a floating base added gives the same FK.
  std::string text = kUrdf;
  const std::string base = "<link name=\"base\">";
  text.insert(text.find(base), "<mujoco><compiler fusestatic=\"false\"/></mujoco>"
                               "<link name=\"world\"/><joint name=\"float\" type=\"floating\">"
                               "<parent link=\"world\"/><child link=\"base\"/></joint>\n");
  const std::string mesh_visual =
      R"(<visual><origin xyz="0 0 0.05"/><geometry><mesh filename="package://toy/meshes/base.STL"/></geometry></visual>)";
  text.erase(text.find(mesh_visual), mesh_visual.size());
  const std::string mesh_col = R"(<collision><geometry><mesh filename="meshes/upper.STL"/></geometry></collision>)";
  text.erase(text.find(mesh_col), mesh_col.size());
  auto mj = testing::load_mujoco_text(text, "toy.urdf");
  const double err = max_error_vs_mujoco(m, mj.get());
  std::printf("toy URDF vs MuJoCo: max error %.3g\n", err);
  EXPECT_LT(err, 1e-12);
}

void bad_mjcf(const std::string& name, const std::string& body, const std::string& want) {
  const fs::path p = write(name, "<mujoco model=\"bad\"><compiler angle=\"radian\"/>\n"
                                 "<worldbody>\n" + body + "\n</worldbody></mujoco>");
  SCOPED_TRACE(name);
  expect_error([&] { load_mjcf(p); }, p, want);
}

TEST(robot_load_mjcf, RejectsBadInputNamingTheFileAndElement) {
  expect_error([] { load_mjcf("/nonexistent/g1.xml"); }, "/nonexistent/g1.xml", "");
  {
    const fs::path p = write("malformed.xml", "<mujoco><worldbody><body name=\"a\"></worldbody>");
    expect_error([&] { load_mjcf(p); }, p, "malformed XML");
  }
  {
    const fs::path p = write("urdf_as_mjcf.xml", "<robot name=\"x\"/>");
    expect_error([&] { load_mjcf(p); }, p, "not an MJCF file");
  }
  bad_mjcf("unknown_type.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" type=\"spring\"/></body></body>",
           "line 3, <joint> 'j': unknown joint type 'spring'");
  bad_mjcf("slide.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" type=\"slide\"/></body></body>",
           "unsupported joint type 'slide'");
  bad_mjcf("ball.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" type=\"ball\"/></body></body>",
           "unsupported joint type 'ball'");
  bad_mjcf("no_name.xml", "<body name=\"a\"><body pos=\"0 0 1\"/></body>", "line 3, <body>: a body needs a name");
  bad_mjcf("two_joints.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j1\"/><joint name=\"j2\"/></body></body>",
           "more than one joint");
  bad_mjcf("unnamed_joint.xml", "<body name=\"a\"><body name=\"b\"><joint/></body></body>", "needs a name");
  bad_mjcf("dup_body.xml", "<body name=\"a\"><body name=\"a\"/></body>", "duplicate body name 'a'");
  bad_mjcf("dup_joint.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\"/></body><body name=\"c\"><joint name=\"j\"/></body></body>",
           "duplicate joint name 'j'");
  bad_mjcf("two_roots.xml", "<body name=\"a\"/><body name=\"b\"/>", "expected one root body");
  bad_mjcf("no_root.xml", "<geom type=\"plane\" size=\"1 1 1\"/>", "found 0");
  bad_mjcf("hinge_root.xml", "<body name=\"a\"><joint name=\"j\"/></body>", "floating base");
  bad_mjcf("free_child.xml", "<body name=\"a\"><body name=\"b\"><freejoint/></body></body>",
           "only allowed on the root");
  bad_mjcf("bad_number.xml", "<body name=\"a\" pos=\"0 0 x\"/>", "pos=\"0 0 x\" is not a list of numbers");
  bad_mjcf("short_quat.xml", "<body name=\"a\" quat=\"1 0 0\"/>", "needs 4 numbers, has 3");
  bad_mjcf("two_orient.xml", "<body name=\"a\" quat=\"1 0 0 0\" euler=\"0 0 0\"/>", "more than one orientation");
  bad_mjcf("bad_range.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" range=\"1 -1\"/></body></body>",
           "range lower > upper");
  bad_mjcf("bad_class.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" class=\"nope\"/></body></body>",
           "unknown default class 'nope'");
  bad_mjcf("bad_childclass.xml", "<body name=\"a\" childclass=\"nope\"/>", "unknown childclass 'nope'");
  bad_mjcf("bad_mesh.xml", "<body name=\"a\"><geom type=\"mesh\" mesh=\"nope\"/></body>", "unknown mesh 'nope'");
  bad_mjcf("bad_geom.xml", "<body name=\"a\"><geom type=\"blob\" size=\"1\"/></body>", "unknown geom type 'blob'");
  bad_mjcf("no_size.xml", "<body name=\"a\"><geom type=\"box\" size=\"1 1\"/></body>", "needs 3 size values");
  bad_mjcf("no_mass.xml", "<body name=\"a\"><inertial pos=\"0 0 0\" diaginertia=\"1 1 1\"/></body>", "needs a mass");
  bad_mjcf("neg_mass.xml", "<body name=\"a\"><inertial mass=\"-1\" diaginertia=\"1 1 1\"/></body>", "negative mass");
  bad_mjcf("frame.xml", "<body name=\"a\"><frame/></body>", "<frame> is not supported");
  bad_mjcf("zero_axis.xml", "<body name=\"a\"><body name=\"b\"><joint name=\"j\" axis=\"0 0 0\"/></body></body>",
           "axis is zero");
}

void bad_urdf(const std::string& name, const std::string& inner, const std::string& want) {
  const fs::path p = write(name, "<robot name=\"bad\">\n" + inner + "\n</robot>");
  SCOPED_TRACE(name);
  expect_error([&] { load_urdf(p); }, p, want);
}

const std::string kTwoLinks = "<link name=\"a\"/><link name=\"b\"/>\n";

TEST(robot_load_urdf, RejectsBadInputNamingTheFileAndElement) {
  expect_error([] { load_urdf("/nonexistent/g1.urdf"); }, "/nonexistent/g1.urdf", "");
  {
    const fs::path p = write("malformed.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
    expect_error([&] { load_urdf(p); }, p, "malformed XML");
  }
  {
    const fs::path p = write("mjcf_as_urdf.urdf", "<mujoco/>");
    expect_error([&] { load_urdf(p); }, p, "not a URDF file");
  }
  bad_urdf("no_links.urdf", "", "no <link> elements");
  bad_urdf("unknown_type.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"hinge\"><parent link=\"a\"/><child link=\"b\"/></joint>",
           "line 3, <joint> 'j': unknown joint type 'hinge'");
  bad_urdf("prismatic.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"prismatic\"><parent link=\"a\"/><child link=\"b\"/></joint>",
           "unsupported joint type 'prismatic'");
  bad_urdf("no_name.urdf", "<link name=\"a\"/>\n<link/>", "line 3, <link>: a link needs a name");
  bad_urdf("dup_link.urdf", "<link name=\"a\"/><link name=\"a\"/>", "duplicate link name 'a'");
  bad_urdf("undefined_child.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"c\"/></joint>",
           "child link 'c' is not defined");
  bad_urdf("undefined_parent.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"fixed\"><parent link=\"z\"/><child link=\"b\"/></joint>",
           "parent link 'z' is not defined");
  bad_urdf("two_roots.urdf", kTwoLinks, "expected one root link (the floating base), found 2: a, b");
  bad_urdf("two_parents.urdf",
           kTwoLinks + "<link name=\"c\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"c\"/></joint>"
                       "<joint name=\"k\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/></joint>",
           "already has a parent joint");
  bad_urdf("cycle.urdf",
           "<link name=\"r\"/>" + kTwoLinks +
               "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
               "<joint name=\"k\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>",
           "2 links unreachable from root 'r'");
  bad_urdf("no_limit.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>",
           "a revolute joint needs <limit>");
  bad_urdf("bad_origin.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"fixed\"><origin xyz=\"1 2\"/><parent link=\"a\"/><child link=\"b\"/></joint>",
           "<origin>: attribute xyz=\"1 2\" needs 3 numbers");
  bad_urdf("no_mass.urdf", "<link name=\"a\"><inertial><inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link>",
           "needs <mass>");
  bad_urdf("bad_inertia.urdf",
           "<link name=\"a\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"nan\" izz=\"1\"/></inertial></link>",
           "iyy=\"nan\" is not a list of numbers");
  bad_urdf("dup_joint.urdf",
           kTwoLinks + "<link name=\"c\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
                       "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"c\"/></joint>",
           "duplicate joint name 'j'");
  bad_urdf("bad_limit.urdf",
           kTwoLinks + "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>"
                       "<limit lower=\"1\" upper=\"0\"/></joint>",
           "lower > upper");
}

TEST(robot_adapt_mjcf, RemovesNewerAttributesAndAbsolutisesFolders) {
  const std::string in = R"(<mujoco model="m">
  <compiler angle="radian" meshdir="meshes" texturedir="/abs/tex"/>
  <default><joint actuatorfrclimited="true"/></default>
  <worldbody><body name="a"><joint name="j" range="-1 1" actuatorfrcrange="-5 5"/></body></worldbody>
  <sensor><jointactuatorfrc name="s" joint="j"/><jointpos name="p" joint="j"/></sensor>
</mujoco>)";
  const std::string out = adapt_mjcf_for_mujoco222(in, "/data/robot");
  EXPECT_EQ(out.find("actuatorfrc"), std::string::npos);
  EXPECT_NE(out.find("jointpos"), std::string::npos);
  EXPECT_NE(out.find("autolimits=\"true\""), std::string::npos);
  EXPECT_NE(out.find("meshdir=\"/data/robot/meshes\""), std::string::npos);
  EXPECT_NE(out.find("texturedir=\"/abs/tex\""), std::string::npos);  // absolute: kept
  EXPECT_NE(out.find("angle=\"radian\""), std::string::npos);
  // Without a compiler element one is added; without source_dir folders are left alone.
  const std::string bare = adapt_mjcf_for_mujoco222("<mujoco><worldbody/></mujoco>");
  EXPECT_NE(bare.find("<compiler autolimits=\"true\""), std::string::npos);
  EXPECT_EQ(bare.find("meshdir"), std::string::npos);
  const std::string with_dir = adapt_mjcf_for_mujoco222("<mujoco><worldbody/></mujoco>", "/x");
  EXPECT_NE(with_dir.find("meshdir=\"/x\""), std::string::npos);
  try {
    adapt_mjcf_for_mujoco222("<mujoco><worldbody>", {}, "model.xml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), "model.xml");
    EXPECT_NE(e.problem().find("malformed XML"), std::string::npos);
  }
  EXPECT_THROW(adapt_mjcf_for_mujoco222("<robot/>"), Error);
}

}  // namespace
}  // namespace sh::robot
