// FK and Jacobians of the built-in G1, of load_mjcf(official xml) and of load_urdf(official
// urdf) against MuJoCo 2.2.2 (mj_kinematics, mj_comPos, mj_jacBody / mj_jacSite / mj_jac) on
// the official MJCF made loadable by adapt_mjcf_for_mujoco222, for 1000 random configurations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "robot_test_util.h"
#include "sh/core/files.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/load.h"
#include "sh/testing/testing.h"

namespace sh::robot {
namespace {

using testing::Config;
using testing::MujocoModel;

constexpr int kConfigs = 1000;
constexpr double kTol = 1e-6;

// The official MJCF in MuJoCo, loaded once for the whole program (meshes take ~1 s).
const MujocoModel* reference(const std::filesystem::path& xml) {
  static std::unique_ptr<MujocoModel> mj;
  if (!mj) {
    const std::string text =
        adapt_mjcf_for_mujoco222(sh::read_file(xml), xml.parent_path(), xml.string());
    mj = testing::load_mujoco_text(text, "g1_29dof_rev_1_0_adapted.xml");
  }
  return mj.get();
}

struct Errors {
  double pos = 0, rot = 0, jac_body = 0, jac_all = 0, site = 0, jac_site = 0, jac_point = 0,
         jac_world_point = 0, axis = 0, com = 0;
  int bodies_compared = 0, sites_compared = 0;
  void print(const char* label) const {
    std::printf(
        "[%s] max errors over %d configurations (%d bodies, %d sites compared):\n"
        "  body xpos %.3g m, xmat %.3g, hinge axis/anchor %.3g\n"
        "  body jacobians: body_jacobian %.3g, body_jacobians %.3g\n"
        "  sites: xpos/xmat %.3g, site_jacobian %.3g\n"
        "  body-fixed points (frame_jacobian) %.3g, world points (jacobian) %.3g, CoM %.3g m\n",
        label, kConfigs, bodies_compared, sites_compared, pos, rot, axis, jac_body, jac_all, site,
        jac_site, jac_point, jac_world_point, com);
  }
};

double max_abs(const Eigen::Ref<const Eigen::MatrixXd>& a) { return a.cwiseAbs().maxCoeff(); }

Eigen::Vector3d mj_vec(const double* p) { return Eigen::Vector3d(p[0], p[1], p[2]); }
Eigen::Matrix3d mj_mat(const double* p) {
  Eigen::Matrix3d R;
  R << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
  return R;
}

// Runs the comparison. `compare_com`: the model's masses are MuJoCo's (built-in and MJCF).
Errors compare(const RobotModel& model, const MujocoModel& mj, bool compare_com) {
  const mjModel* m = mj.m;
  mjData* d = mj.d;
  const int nv = m->nv;
  EXPECT_EQ(nv, model.nv());
  const std::vector<int> cols = testing::dof_map(model, mj);
  RobotData data = make_data(model);
  Eigen::MatrixXd J(6, model.nv());
  std::vector<double> jp(3 * nv), jr(3 * nv);
  std::mt19937 rng(20261215);
  Errors e;
  const int ankle[2] = {mj_name2id(m, mjOBJ_BODY, "left_ankle_roll_link"),
                        mj_name2id(m, mjOBJ_BODY, "right_ankle_roll_link")};
  const int our_ankle[2] = {model.body_index("left_ankle_roll_link"),
                            model.body_index("right_ankle_roll_link")};
  const int torso_mj = mj_name2id(m, mjOBJ_BODY, "torso_link");
  const int torso = model.body_index("torso_link");
  const Eigen::Vector3d toe(0.1, 0.0, -0.02), chest(0.12, -0.2, 0.35);
  for (int it = 0; it < kConfigs; ++it) {
    const Config cfg = testing::random_config(model, &rng);
    testing::mujoco_set(model, cfg, const_cast<MujocoModel*>(&mj));
    forward_kinematics(model, cfg.base_pos, cfg.base_quat, cfg.q, &data);
    body_jacobians(model, &data);
    e.bodies_compared = e.sites_compared = 0;
    for (int b = 0; b < model.nbody(); ++b) {
      const std::string& name = model.bodies[b].name;
      const int mb = mj_name2id(m, mjOBJ_BODY, name.c_str());
      const int ms = mb < 0 ? mj_name2id(m, mjOBJ_SITE, name.c_str()) : -1;  // URDF imu links
      Eigen::Vector3d p;
      Eigen::Matrix3d R;
      if (mb >= 0) {
        p = mj_vec(d->xpos + 3 * mb);
        R = mj_mat(d->xmat + 9 * mb);
        mj_jacBody(m, d, jp.data(), jr.data(), mb);
      } else if (ms >= 0) {
        p = mj_vec(d->site_xpos + 3 * ms);
        R = mj_mat(d->site_xmat + 9 * ms);
        mj_jacSite(m, d, jp.data(), jr.data(), ms);
      } else if (name == "left_toe_link" || name == "right_toe_link") {
        const int side = name[0] == 'l' ? 0 : 1;
        R = mj_mat(d->xmat + 9 * ankle[side]);
        p = mj_vec(d->xpos + 3 * ankle[side]) + R * toe;
        mj_jac(m, d, jp.data(), jr.data(), p.data(), ankle[side]);
      } else {
        continue;  // URDF-only links (camera, lidar, head...): nothing in MuJoCo to compare
      }
      ++e.bodies_compared;
      e.pos = std::max(e.pos, (data.xpos[b] - p).cwiseAbs().maxCoeff());
      e.rot = std::max(e.rot, max_abs(data.xmat[b] - R));
      body_jacobian(model, data, b, J);
      e.jac_body = std::max(e.jac_body, testing::jac_error(J.topRows(3), cols, jp.data(), nv));
      e.jac_body = std::max(e.jac_body, testing::jac_error(J.bottomRows(3), cols, jr.data(), nv));
      const Matrix6Xd& Ja = data.body_jac[b];
      e.jac_all = std::max(e.jac_all, testing::jac_error(Ja.topRows(3), cols, jp.data(), nv));
      e.jac_all = std::max(e.jac_all, testing::jac_error(Ja.bottomRows(3), cols, jr.data(), nv));
    }
    for (int j = 0; j < model.nq(); ++j) {
      const int id = mj_name2id(m, mjOBJ_JOINT, model.joints[j].name.c_str());
      e.axis = std::max(e.axis, (data.xaxis[j] - mj_vec(d->xaxis + 3 * id)).cwiseAbs().maxCoeff());
      e.axis = std::max(e.axis,
                        (data.xanchor[j] - mj_vec(d->xanchor + 3 * id)).cwiseAbs().maxCoeff());
    }
    for (size_t s = 0; s < model.sites.size(); ++s) {
      const int ms = mj_name2id(m, mjOBJ_SITE, model.sites[s].name.c_str());
      if (ms < 0) continue;
      ++e.sites_compared;
      e.site = std::max(e.site, (data.site_xpos[s] - mj_vec(d->site_xpos + 3 * ms)).cwiseAbs().maxCoeff());
      e.site = std::max(e.site, max_abs(data.site_xmat[s] - mj_mat(d->site_xmat + 9 * ms)));
      site_jacobian(model, data, static_cast<int>(s), J);
      mj_jacSite(m, d, jp.data(), jr.data(), ms);
      e.jac_site = std::max(e.jac_site, testing::jac_error(J.topRows(3), cols, jp.data(), nv));
      e.jac_site = std::max(e.jac_site, testing::jac_error(J.bottomRows(3), cols, jr.data(), nv));
    }
    // Body-fixed points: the toe point in each ankle roll link and a point off the chest.
    for (int side = 0; side < 2; ++side) {
      frame_jacobian(model, data, our_ankle[side], toe, J);
      const Eigen::Vector3d p =
          mj_vec(d->xpos + 3 * ankle[side]) + mj_mat(d->xmat + 9 * ankle[side]) * toe;
      mj_jac(m, d, jp.data(), jr.data(), p.data(), ankle[side]);
      e.jac_point = std::max(e.jac_point, testing::jac_error(J.topRows(3), cols, jp.data(), nv));
      e.jac_point = std::max(e.jac_point, testing::jac_error(J.bottomRows(3), cols, jr.data(), nv));
    }
    {
      frame_jacobian(model, data, torso, chest, J);
      const Eigen::Vector3d p = mj_vec(d->xpos + 3 * torso_mj) + mj_mat(d->xmat + 9 * torso_mj) * chest;
      mj_jac(m, d, jp.data(), jr.data(), p.data(), torso_mj);
      e.jac_point = std::max(e.jac_point, testing::jac_error(J.topRows(3), cols, jp.data(), nv));
      e.jac_point = std::max(e.jac_point, testing::jac_error(J.bottomRows(3), cols, jr.data(), nv));
      // jacobian() with a world point (here: the base position, far from the torso).
      Eigen::MatrixXd Jp(3, model.nv()), Jr(3, model.nv());
      jacobian(model, data, torso, cfg.base_pos, Jp, Jr);
      mj_jac(m, d, jp.data(), jr.data(), cfg.base_pos.data(), torso_mj);
      e.jac_world_point = std::max(e.jac_world_point, testing::jac_error(Jp, cols, jp.data(), nv));
      e.jac_world_point = std::max(e.jac_world_point, testing::jac_error(Jr, cols, jr.data(), nv));
    }
    if (compare_com) {
      const int root = mj_name2id(m, mjOBJ_BODY, model.bodies[0].name.c_str());
      e.com = std::max(e.com, (center_of_mass(model, data) - mj_vec(d->subtree_com + 3 * root))
                                  .cwiseAbs()
                                  .maxCoeff());
    }
  }
  return e;
}

void expect_within(const Errors& e, double tol) {
  EXPECT_LT(e.pos, tol);
  EXPECT_LT(e.rot, tol);
  EXPECT_LT(e.axis, tol);
  EXPECT_LT(e.jac_body, tol);
  EXPECT_LT(e.jac_all, tol);
  EXPECT_LT(e.jac_point, tol);
  EXPECT_LT(e.jac_world_point, tol);
  EXPECT_LT(e.site, tol);
  EXPECT_LT(e.jac_site, tol);
  EXPECT_LT(e.com, tol);
}

TEST(robot_mujoco, BuiltInModelMatchesMujocoOnTheOfficialMjcf) {
  SH_REQUIRE_SHARED(xml, testing::kG1Xml);
  const MujocoModel* mj = reference(xml);
  ASSERT_EQ(mj->m->nq, 36);
  ASSERT_EQ(mj->m->nv, 35);
  const Errors e = compare(g1_model(), *mj, true);
  e.print("built-in g1");
  EXPECT_EQ(e.bodies_compared, 32);  // 30 MuJoCo bodies + 2 toe frames
  EXPECT_EQ(e.sites_compared, 2);
  expect_within(e, kTol);
}

TEST(robot_mujoco, LoadedMjcfMatchesMujoco) {
  SH_REQUIRE_SHARED(xml, testing::kG1Xml);
  const MujocoModel* mj = reference(xml);
  const RobotModel model = load_mjcf(xml);
  const Errors e = compare(model, *mj, true);
  e.print("load_mjcf");
  EXPECT_EQ(e.bodies_compared, 30);
  EXPECT_EQ(e.sites_compared, 2);
  expect_within(e, kTol);
}

// The official URDF in MuJoCo itself: MuJoCo's URDF reader with the file's own commented-out
// floating base put back (as its "[CAUTION] uncomment when convert to mujoco" note says), fixed
// links kept as bodies (fusestatic off) and the meshes found by an absolute meshdir.
const MujocoModel* urdf_reference(const std::filesystem::path& urdf) {
  static std::unique_ptr<MujocoModel> mj;
  if (!mj) {
    std::string text = sh::read_file(urdf);
    const std::string meshdir = "<compiler meshdir=\"meshes\"";
    const size_t at = text.find(meshdir);
    if (at == std::string::npos) throw std::runtime_error("URDF: no <mujoco><compiler meshdir>");
    text.replace(at, meshdir.size(),
                 "<compiler fusestatic=\"false\" meshdir=\"" +
                     (urdf.parent_path() / "meshes").string() + "\"");
    const std::string pelvis = "<link name=\"pelvis\">";
    const size_t p = text.find(pelvis);
    if (p == std::string::npos) throw std::runtime_error("URDF: no pelvis link");
    text.insert(p,
                "<link name=\"world\"></link>\n  <joint name=\"floating_base_joint\" "
                "type=\"floating\">\n    <parent link=\"world\"/>\n    <child "
                "link=\"pelvis\"/>\n  </joint>\n  ");
    mj = testing::load_mujoco_text(text, "g1_29dof_rev_1_0_floating.urdf");
  }
  return mj.get();
}

TEST(robot_mujoco, LoadedUrdfMatchesMujocoOnTheOfficialUrdf) {
  SH_REQUIRE_SHARED(urdf, testing::kG1Urdf);
  const MujocoModel* mj = urdf_reference(urdf);
  ASSERT_EQ(mj->m->nq, 36);
  const RobotModel model = load_urdf(urdf);
  const Errors e = compare(model, *mj, true);
  e.print("load_urdf vs MuJoCo on the URDF");
  EXPECT_EQ(e.bodies_compared, 39);
  expect_within(e, kTol);
}

// Across the two official files: the URDF's rpy angles and the MJCF's quaternions (printed to
// 6 significant digits) are not the same numbers; they differ by up to ~1.5e-6 rad, so here
// the bound is 1e-5 (positions still agree to ~6e-7 m).
TEST(robot_mujoco, LoadedUrdfMatchesMujocoOnTheOfficialMjcfToTheFilesPrecision) {
  SH_REQUIRE_SHARED(xml, testing::kG1Xml);
  SH_REQUIRE_SHARED(urdf, testing::kG1Urdf);
  const MujocoModel* mj = reference(xml);
  const RobotModel model = load_urdf(urdf);
  // The URDF's masses differ (head and logo are links of their own there), so no CoM check.
  const Errors e = compare(model, *mj, false);
  e.print("load_urdf vs MuJoCo on the MJCF");
  EXPECT_EQ(e.bodies_compared, 32);  // 30 bodies + the imu_in_pelvis / imu_in_torso links
  EXPECT_LT(e.pos, 1e-6);
  expect_within(e, 1e-5);
}

// The built-in table equals the loaded official MJCF and MuJoCo's compiled model.
TEST(robot_mujoco, BuiltInLimitsMassesInertiasEqualTheOfficialMjcf) {
  SH_REQUIRE_SHARED(xml, testing::kG1Xml);
  const RobotModel& g1 = g1_model();
  const RobotModel mjcf = load_mjcf(xml);
  ASSERT_EQ(mjcf.nbody(), 30);
  ASSERT_EQ(mjcf.nq(), 29);
  EXPECT_EQ(mjcf.name, "g1_29dof_rev_1_0");
  EXPECT_NEAR(mjcf.base_pos0.z(), 0.793, 1e-12);
  for (int b = 0; b < mjcf.nbody(); ++b) {
    const Body& x = g1.bodies[b];
    const Body& y = mjcf.bodies[b];
    SCOPED_TRACE(y.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.joint, y.joint);
    EXPECT_NEAR((x.pos - y.pos).norm(), 0.0, 1e-12);
    EXPECT_NEAR((x.quat - y.quat).norm(), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(x.mass, y.mass);
    EXPECT_NEAR((x.com - y.com).norm(), 0.0, 1e-12);
    EXPECT_NEAR((x.inertia - y.inertia).cwiseAbs().maxCoeff(), 0.0, 1e-12);
    ASSERT_EQ(x.visuals.size(), y.visuals.size());
    for (size_t v = 0; v < x.visuals.size(); ++v) {
      EXPECT_EQ(x.visuals[v].mesh, y.visuals[v].mesh);
      EXPECT_EQ(std::filesystem::path(y.visuals[v].file).filename().string(), x.visuals[v].file);
      EXPECT_TRUE(std::filesystem::exists(y.visuals[v].file)) << y.visuals[v].file;
    }
  }
  for (int j = 0; j < mjcf.nq(); ++j) {
    const Joint& x = g1.joints[j];
    const Joint& y = mjcf.joints[j];
    SCOPED_TRACE(y.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.body, y.body);
    EXPECT_DOUBLE_EQ(x.lower, y.lower);
    EXPECT_DOUBLE_EQ(x.upper, y.upper);
    EXPECT_DOUBLE_EQ(x.effort_limit, y.effort_limit);
    EXPECT_NEAR((x.axis - y.axis).norm(), 0.0, 1e-15);
    EXPECT_TRUE(std::isinf(y.velocity_limit));  // the MJCF has none; the built-in's are URDF's
  }
  ASSERT_EQ(mjcf.sites.size(), g1.sites.size());
  for (size_t s = 0; s < g1.sites.size(); ++s) {
    EXPECT_EQ(g1.sites[s].name, mjcf.sites[s].name);
    EXPECT_EQ(g1.sites[s].body, mjcf.sites[s].body);
    EXPECT_NEAR((g1.sites[s].pos - mjcf.sites[s].pos).norm(), 0.0, 1e-15);
  }
  EXPECT_EQ(mjcf.isaaclab_index, g1.isaaclab_index);
  // Against MuJoCo's compiled model: masses, ranges and the total.
  const MujocoModel* mj = reference(xml);
  double mj_total = 0;
  for (int b = 1; b < mj->m->nbody; ++b) {
    mj_total += mj->m->body_mass[b];
    const int ours = g1.body_index(mj_id2name(mj->m, mjOBJ_BODY, b));
    ASSERT_GE(ours, 0);
    EXPECT_NEAR(g1.bodies[ours].mass, mj->m->body_mass[b], 1e-12);
  }
  for (int j = 0; j < g1.nq(); ++j) {
    const int id = mj_name2id(mj->m, mjOBJ_JOINT, g1.joints[j].name.c_str());
    ASSERT_GE(id, 0);
    EXPECT_EQ(mj->m->jnt_limited[id], 1);
    EXPECT_NEAR(mj->m->jnt_range[2 * id], g1.joints[j].lower, 1e-12);
    EXPECT_NEAR(mj->m->jnt_range[2 * id + 1], g1.joints[j].upper, 1e-12);
    EXPECT_EQ(mj->m->jnt_qposadr[id], 7 + j);  // hardware order is MuJoCo's qpos order
  }
  EXPECT_NEAR(g1.total_mass(), mj_total, 1e-9);
  EXPECT_NEAR(mjcf.total_mass(), mj_total, 1e-9);
  std::printf("total mass: built-in %.4f kg, MuJoCo %.4f kg\n", g1.total_mass(), mj_total);
}

TEST(robot_mujoco, BuiltInVelocityLimitsAndUrdfTreeEqualTheOfficialUrdf) {
  SH_REQUIRE_SHARED(urdf, testing::kG1Urdf);
  const RobotModel& g1 = g1_model();
  const RobotModel u = load_urdf(urdf);
  EXPECT_EQ(u.name, "g1_29dof_rev_1_0");
  ASSERT_EQ(u.nq(), 29);
  EXPECT_EQ(u.nbody(), 39);  // every link, fixed ones welded
  for (int j = 0; j < 29; ++j) {
    SCOPED_TRACE(g1.joints[j].name);
    EXPECT_EQ(u.joints[j].name, g1.joints[j].name);  // depth first = hardware order
    EXPECT_DOUBLE_EQ(u.joints[j].velocity_limit, g1.joints[j].velocity_limit);
    // The URDF gives some ranges with more digits (1.972222054 vs the MJCF's 1.97222).
    EXPECT_NEAR(u.joints[j].lower, g1.joints[j].lower, 1e-5);
    EXPECT_NEAR(u.joints[j].upper, g1.joints[j].upper, 1e-5);
  }
  // URDF efforts: ankles and waist roll / pitch are 35 N m there, 50 in the MJCF.
  EXPECT_DOUBLE_EQ(u.joints[u.joint_index("left_ankle_pitch_joint")].effort_limit, 35.0);
  EXPECT_DOUBLE_EQ(g1.joints[g1.joint_index("left_ankle_pitch_joint")].effort_limit, 50.0);
  EXPECT_NEAR(u.total_mass(), g1.total_mass(), 0.01);  // both ~33.34 kg, split differently
  EXPECT_EQ(u.isaaclab_index, g1.isaaclab_index);
  const int torso = u.body_index("torso_link");
  ASSERT_GE(torso, 0);
  EXPECT_DOUBLE_EQ(u.bodies[torso].mass, 6.78);
  EXPECT_GE(u.body_index("d435_link"), 0);
  EXPECT_EQ(u.bodies[u.body_index("d435_link")].joint, -1);
}

// adapt_mjcf_for_mujoco222 is what makes the official file loadable: without it MuJoCo 2.2.2
// refuses it (the brief's premise, checked here so a future libmujoco would be noticed).
TEST(robot_mujoco, Mujoco222RejectsTheOfficialFileUnadaptedAndLoadsItAdapted) {
  SH_REQUIRE_SHARED(xml, testing::kG1Xml);
  const std::string raw = sh::read_file(xml);
  EXPECT_THROW(testing::load_mujoco_text(raw, "raw.xml"), std::runtime_error);
  const std::string adapted = adapt_mjcf_for_mujoco222(raw, xml.parent_path(), xml.string());
  EXPECT_EQ(adapted.find("actuatorfrcrange"), std::string::npos);
  EXPECT_EQ(adapted.find("actuatorfrclimited"), std::string::npos);
  EXPECT_NE(adapted.find("autolimits=\"true\""), std::string::npos);
  EXPECT_NE(adapted.find(xml.parent_path().lexically_normal().string() + "/meshes"), std::string::npos);
  const auto mj = testing::load_mujoco_text(adapted, "any_name_at_all.xml");
  EXPECT_EQ(mj->m->nu, 29);
  EXPECT_EQ(mj->m->nbody, 31);  // world + 30
}

}  // namespace
}  // namespace sh::robot
