// The real BEAT2 clip (2_scott_0_1_1, 1906 frames at 30 fps) through the whole retargeter:
// what the issue asks to be shown, measured on the output itself.
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "real_clip.h"
#include "sh/motion/resample.h"
#include "sh/motion/rotation.h"
#include "sh/retarget/human.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/load.h"

namespace {

using sh::retarget::RobotMotion;
const sh::robot::RobotModel& g1() { return sh::robot::g1_model(); }

// Lowest point of the feet' geometry, computed here from the geoms (independent of the
// library's lowest_point): box corners, sphere bottoms, capsule end caps.
double feet_lowest(const sh::retarget::RobotFrame& f) {
  static sh::robot::RobotData data = sh::robot::make_data(g1());
  sh::robot::forward_kinematics(g1(), f.root_pos, f.root_rot, f.dof_pos, &data);
  double z = 1e9;
  for (const char* name : {"left_ankle_roll_link", "right_ankle_roll_link"}) {
    const int b = g1().body_index(name);
    EXPECT_GE(b, 0);
    EXPECT_FALSE(g1().bodies[b].geoms.empty());
    for (const auto& g : g1().bodies[b].geoms) {
      const Eigen::Matrix3d R = data.xmat[b] * sh::motion::quat_to_matrix(g.quat);
      const Eigen::Vector3d c = data.xpos[b] + data.xmat[b] * g.pos;
      if (g.type == sh::robot::GeomType::kBox) {
        for (int k = 0; k < 8; ++k) {
          const Eigen::Vector3d corner(k & 1 ? g.size[0] : -g.size[0], k & 2 ? g.size[1] : -g.size[1],
                                       k & 4 ? g.size[2] : -g.size[2]);
          z = std::min(z, (c + R * corner).z());
        }
      } else if (g.type == sh::robot::GeomType::kSphere) {
        z = std::min(z, c.z() - g.size[0]);
      } else {
        for (int s = -1; s <= 1; s += 2) z = std::min(z, (c + R * Eigen::Vector3d(0, 0, s * g.size[1])).z() - g.size[0]);
      }
    }
  }
  return z;
}

TEST(RealClip, EveryFrameRetargeted) {
  SH_REQUIRE_REAL_CLIP(rc);
  EXPECT_EQ(rc->clip.frames(), 1906);
  ASSERT_EQ(rc->whole.ik.size(), 1906u);
  const int resampled = sh::motion::resampled_length(1906, 30, 50);
  EXPECT_EQ(resampled, 3176);
  // 3176 frames of motion, then 1.0 s back to the standing pose.
  EXPECT_EQ(rc->whole.motion.size(), resampled + 50);
  EXPECT_DOUBLE_EQ(rc->whole.motion.fps, 50.0);
  for (const auto& f : rc->whole.motion.frames) {
    ASSERT_TRUE(f.root_pos.allFinite() && f.root_rot.allFinite() && f.dof_pos.allFinite() && f.dof_vel.allFinite());
    ASSERT_EQ(f.dof_pos.size(), 29);
    EXPECT_NEAR(f.root_rot.norm(), 1.0, 1e-12);
    EXPECT_GE(f.root_rot[0], 0.0);
  }
  std::printf("IK %.0f frames/s on the whole clip (%.3f s), human height %.3f m, scale ratio %.4f\n",
              1906 / rc->whole.seconds, rc->whole.seconds, rc->whole.human_height, rc->whole.scale_ratio);
  // GMR's height heuristic from the clip's betas.
  EXPECT_NEAR(rc->whole.human_height, 1.66 + 0.1 * rc->clip.betas[0], 1e-12);
  EXPECT_NEAR(rc->whole.scale_ratio, rc->whole.human_height / 1.8, 1e-12);
}

TEST(RealClip, NoJointOutsideItsLimits) {
  SH_REQUIRE_REAL_CLIP(rc);
  const Eigen::VectorXd lo = g1().lower_limits(), hi = g1().upper_limits();
  double margin = 1e9;
  for (const auto& f : rc->whole.motion.frames) {
    for (int j = 0; j < 29; ++j) {
      ASSERT_GE(f.dof_pos[j], lo[j]) << g1().joints[j].name;
      ASSERT_LE(f.dof_pos[j], hi[j]) << g1().joints[j].name;
      margin = std::min({margin, f.dof_pos[j] - lo[j], hi[j] - f.dof_pos[j]});
    }
  }
  // And inside GMR's narrower IK ranges (e.g. elbow <= 1.7 rad).
  const int elbow = g1().joint_index("left_elbow_joint");
  for (const auto& f : rc->whole.motion.frames) ASSERT_LE(f.dof_pos[elbow], 1.7);
  for (const auto& r : rc->whole.ik) ASSERT_LE(r.pose.q[elbow], 1.7);
  std::printf("smallest joint-limit margin: %.3g rad\n", margin);
}

TEST(RealClip, FeetNeverBelowTheFloorAndOnIt) {
  SH_REQUIRE_REAL_CLIP(rc);
  double lowest = 1e9;
  int on_floor = 0;
  std::vector<double> zs;
  for (const auto& f : rc->whole.motion.frames) {
    const double z = feet_lowest(f);
    zs.push_back(z);
    lowest = std::min(lowest, z);
    if (z < 1e-6) ++on_floor;
  }
  std::printf("lowest foot point %.3g m; a foot on the floor (< 1 um) in %d of %d frames\n", lowest,
              on_floor, rc->whole.motion.size());
  std::vector<double> sorted = zs;
  std::sort(sorted.begin(), sorted.end());
  std::printf("lowest foot point percentiles: 50%% %.3f, 90%% %.3f, 99%% %.3f, max %.3f m\n",
              sorted[sorted.size() / 2], sorted[sorted.size() * 9 / 10], sorted[sorted.size() * 99 / 100], sorted.back());
  for (size_t t = 0; t < zs.size(); t += 160) std::printf("%.3f ", zs[t]);
  std::printf("\n");
  EXPECT_GE(lowest, -1e-9);
  // Mode "per_frame" (the default): one foot rests on the floor in every frame.
  EXPECT_EQ(on_floor, rc->whole.motion.size());
  EXPECT_LE(sorted.back(), 1e-6);
  // Why per frame: straight from the IK (before any shift) the lower of the two toe points
  // wanders by centimetres over the clip, following the human's foot joints.
  sh::robot::RobotData d = sh::robot::make_data(g1());
  double tmin = 1e9, tmax = -1e9;
  for (const auto& r : rc->whole.ik) {
    sh::robot::forward_kinematics(g1(), r.pose.base_pos, r.pose.base_quat, r.pose.q, &d);
    const double z = std::min(d.xpos[g1().body_index("left_toe_link")].z(), d.xpos[g1().body_index("right_toe_link")].z());
    tmin = std::min(tmin, z);
    tmax = std::max(tmax, z);
  }
  std::printf("lower toe point straight from the IK: %.3f .. %.3f m\n", tmin, tmax);
}

TEST(RealClip, NoJointVelocityAboveItsLimit) {
  SH_REQUIRE_REAL_CLIP(rc);
  const Eigen::VectorXd vl = g1().velocity_limits();
  const RobotMotion& m = rc->whole.motion;
  double worst = 0;
  for (int t = 0; t < m.size(); ++t) {
    for (int j = 0; j < 29; ++j) {
      ASSERT_LE(std::abs(m.frames[t].dof_vel[j]), vl[j] * (1 + 1e-9)) << g1().joints[j].name << " frame " << t;
      worst = std::max(worst, std::abs(m.frames[t].dof_vel[j]) / vl[j]);
      if (t > 0) {
        const double fd = (m.frames[t].dof_pos[j] - m.frames[t - 1].dof_pos[j]) * m.fps;
        ASSERT_LE(std::abs(fd), vl[j] * (1 + 1e-9)) << g1().joints[j].name << " frame " << t;
      }
      // dof_vel is the central difference of dof_pos (one-sided at the ends).
      const int a = std::max(0, t - 1), b = std::min(m.size() - 1, t + 1);
      const double cd = (m.frames[b].dof_pos[j] - m.frames[a].dof_pos[j]) * m.fps / (b - a);
      ASSERT_NEAR(m.frames[t].dof_vel[j], cd, 1e-9);
    }
  }
  std::printf("largest |joint velocity| / hardware limit: %.3f\n", worst);
}

TEST(RealClip, MatchedBodyPositionErrors) {
  SH_REQUIRE_REAL_CLIP(rc);
  const auto& cfg = rc->config;
  double sum = 0;
  int tracked = 0;
  std::printf("%-26s %-15s %9s %9s %9s\n", "robot body", "human joint", "mean cm", "max cm", "rot deg");
  for (size_t i = 0; i < cfg.match.size(); ++i) {
    double s = 0, mx = 0, rs = 0;
    for (const auto& r : rc->whole.ik) {
      s += r.stats.pos_error[i];
      mx = std::max(mx, r.stats.pos_error[i]);
      rs += r.stats.rot_error[i];
    }
    const double mean = s / rc->whole.ik.size();
    const bool pos_tracked = cfg.match[i].pos_weight[1] > 0;
    std::printf("%-26s %-15s %9.2f %9.2f %9.2f%s\n", cfg.match[i].robot_body.c_str(), cfg.match[i].human_joint.c_str(),
                100 * mean, 100 * mx, rs / rc->whole.ik.size() * 180 / M_PI, pos_tracked ? "" : "  (orientation only)");
    if (pos_tracked) {
      sum += mean;
      ++tracked;
    }
  }
  const double mean = sum / tracked;
  std::printf("mean over the %d position-tracked bodies: %.2f cm\n", tracked, 100 * mean);
  EXPECT_LT(mean, 0.08);
  // The bodies GMR weights 100 (pelvis, toes) are tracked to about a centimetre.
  for (const char* b : {"pelvis", "left_toe_link", "right_toe_link"}) {
    for (size_t i = 0; i < cfg.match.size(); ++i) {
      if (cfg.match[i].robot_body != b) continue;
      double s = 0;
      for (const auto& r : rc->whole.ik) s += r.stats.pos_error[i];
      EXPECT_LT(s / rc->whole.ik.size(), 0.015) << b;
    }
  }
  int smax = 0;
  double ssum = 0;
  for (const auto& r : rc->whole.ik) {
    smax = std::max(smax, r.stats.solves);
    ssum += r.stats.solves;
    ASSERT_GE(r.stats.solves, 2);
    ASSERT_LE(r.stats.solves, 22);  // GMR's stop rule: at most 1 + 10 solves per stage
  }
  std::printf("IK solves per frame: mean %.2f, max %d\n", ssum / rc->whole.ik.size(), smax);
}

TEST(RealClip, ChunkedEqualsWholeClip) {
  SH_REQUIRE_REAL_CLIP(rc);
  const RobotMotion& a = rc->whole.motion;
  const RobotMotion& b = rc->chunked.motion;
  ASSERT_EQ(a.size(), b.size());
  double dq = 0, dp = 0, dr = 0, dv = 0;
  for (int t = 0; t < a.size(); ++t) {
    dq = std::max(dq, (a.frames[t].dof_pos - b.frames[t].dof_pos).cwiseAbs().maxCoeff());
    dv = std::max(dv, (a.frames[t].dof_vel - b.frames[t].dof_vel).cwiseAbs().maxCoeff());
    dp = std::max(dp, (a.frames[t].root_pos - b.frames[t].root_pos).cwiseAbs().maxCoeff());
    dr = std::max(dr, (a.frames[t].root_rot - b.frames[t].root_rot).cwiseAbs().maxCoeff());
  }
  std::printf("chunked (128) vs whole: joints %.3g rad, velocities %.3g rad/s, root %.3g m, quat %.3g\n", dq, dv, dp, dr);
  EXPECT_LE(dq, 1e-6);
  EXPECT_LE(dv, 1e-6);
  EXPECT_LE(dp, 1e-6);
  EXPECT_LE(dr, 1e-6);
}

TEST(RealClip, OfficialMjcfGivesTheSameMotion) {
  SH_REQUIRE_REAL_CLIP(rc);
  SH_REQUIRE_SHARED(mjcf, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  // The official file has no toe bodies: the config's robot_frames put the toe points on the
  // ankle roll links, where GMR's MJCF welds its dummy bodies.
  const sh::robot::RobotModel official = sh::robot::load_robot(mjcf.string());
  ASSERT_LT(official.body_index("left_toe_link"), 0);
  auto cfg = rc->config;
  cfg.output.velocity_clamp = false;  // the MJCF has no velocity limits; compare the IK alone
  auto ref_cfg = cfg;
  const auto a = sh::retarget::retarget_clip(official, sh::body::standin_body(), rc->clip.betas,
                                             rc->clip.poses.topRows(300), rc->clip.trans.topRows(300), 30, cfg);
  const auto b = sh::retarget::retarget_clip(g1(), sh::body::standin_body(), rc->clip.betas,
                                             rc->clip.poses.topRows(300), rc->clip.trans.topRows(300), 30, ref_cfg);
  ASSERT_EQ(a.ik.size(), b.ik.size());
  double d = 0;
  for (size_t t = 0; t < a.ik.size(); ++t) d = std::max(d, (a.ik[t].pose.q - b.ik[t].pose.q).cwiseAbs().maxCoeff());
  std::printf("official MJCF vs built-in G1: joints differ by at most %.2g rad over 300 frames\n", d);
  EXPECT_LT(d, 1e-6);
}

TEST(RealClip, FacesForwardAndStartsAndEndsStanding) {
  SH_REQUIRE_REAL_CLIP(rc);
  const RobotMotion& m = rc->whole.motion;
  // The speaker faces the camera (+Z in BEAT2); after the input conversion the robot faces +X.
  double c = 0, s = 0;
  for (const auto& f : m.frames) {
    const Eigen::Matrix3d R = sh::motion::quat_to_matrix(f.root_rot);
    c += R(0, 0);
    s += R(1, 0);
  }
  EXPECT_LT(std::abs(std::atan2(s, c)), 0.5);
  // First frame: the standing pose; last frame: back to it (transitions at the speech ends).
  const auto& cfg = rc->config;
  const Eigen::VectorXd stand = sh::retarget::standing_joints(g1(), cfg);  // "g1_default"
  EXPECT_EQ(stand, sh::robot::g1_default_pose(g1()));
  EXPECT_LE((m.frames.front().dof_pos - stand).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((m.frames.back().dof_pos - stand).cwiseAbs().maxCoeff(), 1e-2);
  // Half a second in, the motion itself (not the standing pose) is playing.
  EXPECT_GT((m.frames[40].dof_pos - stand).cwiseAbs().maxCoeff(), 0.05);
}

// ---- Heading / origin canonicalisation (input_frame.canonicalize) and the standing pose.

struct RootAt {
  int frame;
  double x, y, z, qw, qx, qy, qz;
};
// Output frames of the whole clip before canonicalisation existed (the retargeter of
// 2026-12, i.e. input_frame.canonicalize false and the old standing pose, unitree_rl_gym's
// legs): the clip's own world heading and origin (x 0.9 h / 1.8).
constexpr RootAt kRootBefore[] = {
    {0, -0.310366572, 0.171336638, 0.784611327, 0.999831876, 0.0, 0.0, -0.018336317},
    {1, -0.310366378, 0.171336657, 0.784728485, 0.999831685, -0.000168831, -0.000216860, -0.018344652},
    {40, -0.311648386, 0.163795117, 0.798542577, 0.997025652, -0.044549120, -0.062331328, -0.008368437},
    {1000, 0.212334729, -0.095671509, 0.805308556, 0.989594928, -0.029158502, -0.086226950, 0.111429682},
    {3175, -0.196912316, 0.121788396, 0.790242778, 0.991553465, -0.061450427, -0.099225964, -0.056566590},
    {3225, -0.196912316, 0.121788396, 0.784611327, 0.998692053, 0.0, 0.0, -0.051129093},
};
// The same frames with the defaults: canonicalised (the first frame's pelvis over the origin,
// facing +X) and the G1 default standing pose (knees 0.669: the standing frames 0 and 3225
// stand 2.7 cm lower; the motion's frames 40 .. 3175 keep their heights exactly).
constexpr RootAt kRootNow[] = {
    {0, -0.005463588, 0.000067207, 0.757501583, 0.999999051, 0.0, 0.0, 0.001377593},
    {1, -0.005463395, 0.000067233, 0.757890726, 0.999999025, -0.000164523, -0.000220146, 0.001369257},
    {40, -0.006447121, -0.007518982, 0.798542577, 0.996996869, -0.043311684, -0.063197442, 0.011288216},
    {1000, 0.527356810, -0.246128698, 0.805308556, 0.987205930, -0.027452986, -0.086785014, 0.130916567},
    {3175, 0.109855660, -0.044970195, 0.790242778, 0.992475908, -0.059482378, -0.100418094, -0.037008448},
    {3225, 0.109855660, -0.044970195, 0.757501583, 0.999505915, 0.0, 0.0, -0.031431280},
};

void expect_root(const RobotMotion& m, const RootAt& g, const char* what) {
  ASSERT_LT(g.frame, m.size());
  const auto& f = m.frames[g.frame];
  const double tol = 1e-8;  // the numbers have 9 decimals
  EXPECT_NEAR(f.root_pos.x(), g.x, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_pos.y(), g.y, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_pos.z(), g.z, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_rot[0], g.qw, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_rot[1], g.qx, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_rot[2], g.qy, tol) << what << " frame " << g.frame;
  EXPECT_NEAR(f.root_rot[3], g.qz, tol) << what << " frame " << g.frame;
}

double heading(const sh::motion::Quat& q) {
  const Eigen::Matrix3d R = sh::motion::quat_to_matrix(q);
  return std::atan2(R(1, 0), R(0, 0));
}

TEST(RealClip, StartsAtTheOriginFacingX) {
  SH_REQUIRE_REAL_CLIP(rc);
  ASSERT_TRUE(rc->config.canonicalize);
  const RobotMotion& m = rc->whole.motion;
  const auto& f0 = m.frames.front();
  std::printf("first output frame: root (%.4f, %.4f, %.4f) m, heading %.4f rad\n", f0.root_pos.x(), f0.root_pos.y(),
              f0.root_pos.z(), heading(f0.root_rot));
  // The standing pose under the first smoothed frame: within the IK's pelvis residual and the
  // first 80 ms of motion of the origin.
  EXPECT_LE(f0.root_pos.head<2>().norm(), 0.01);
  EXPECT_LE(std::abs(heading(f0.root_rot)), 0.01);
  const auto& ik0 = rc->whole.ik.front().pose;
  EXPECT_LE(ik0.base_pos.head<2>().norm(), 0.01);
  EXPECT_LE(std::abs(heading(ik0.base_quat)), 0.01);
  for (const RootAt& g : kRootNow) expect_root(m, g, "defaults");
}

TEST(RealClip, CanonicalisationOffGivesThePreviousRoot) {
  SH_REQUIRE_REAL_CLIP(rc);
  // 700 input frames: output frames 0 .. 1150 equal the whole clip's (4 frames of look-ahead).
  const auto cfg = sh::retarget::load_config(
      {}, {"input_frame.canonicalize=false",
           R"(output.standing_pose={"left_hip_pitch_joint": -0.1, "right_hip_pitch_joint": -0.1,
               "left_knee_joint": 0.3, "right_knee_joint": 0.3,
               "left_ankle_pitch_joint": -0.2, "right_ankle_pitch_joint": -0.2,
               "left_shoulder_pitch_joint": 0.2, "right_shoulder_pitch_joint": 0.2,
               "left_shoulder_roll_joint": 0.2, "right_shoulder_roll_joint": -0.2,
               "left_elbow_joint": 0.6, "right_elbow_joint": 0.6})"});
  const auto r = sh::retarget::retarget_clip(g1(), sh::body::standin_body(), rc->clip.betas,
                                             rc->clip.poses.topRows(700), rc->clip.trans.topRows(700), 30, cfg);
  for (const RootAt& g : kRootBefore) {
    if (g.frame <= 1100) expect_root(r.motion, g, "canonicalize off, old standing pose");
  }
}

TEST(RealClip, CanonicalisationMovesTheRootRigidlyAndNoJoint) {
  SH_REQUIRE_REAL_CLIP(rc);
  const auto off_cfg = sh::retarget::load_config({}, {"input_frame.canonicalize=false"});
  const auto off = sh::retarget::retarget_clip(g1(), sh::body::standin_body(), rc->clip.betas,
                                               rc->clip.poses.topRows(700), rc->clip.trans.topRows(700), 30, off_cfg);
  // The transform the retargeter took from the clip's first frame.
  sh::retarget::HumanTargets ht(sh::body::standin_body(), rc->clip.betas, rc->config);
  const double yaw = ht.canonicalize_from(rc->clip.poses.row(0).data(), rc->clip.trans.row(0).transpose());
  const Eigen::Vector3d o = ht.canonical_origin() * (0.9 * ht.ratio());  // the pelvis scale 0.9
  std::printf("canonical transform: heading %.4f rad removed, origin (%.4f, %.4f) m (scaled)\n", yaw, o.x(), o.y());
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  double dj = 0, dp = 0, dr = 0;
  for (int t = 0; t <= 1100; ++t) {
    const auto& a = rc->whole.motion.frames[t];
    const auto& b = off.motion.frames[t];
    dj = std::max(dj, (a.dof_pos - b.dof_pos).cwiseAbs().maxCoeff());
    dp = std::max(dp, (a.root_pos - Rz * (b.root_pos - o)).cwiseAbs().maxCoeff());
    dr = std::max(dr, (sh::motion::quat_to_matrix(a.root_rot) - Rz * sh::motion::quat_to_matrix(b.root_rot)).cwiseAbs().maxCoeff());
  }
  std::printf("canonicalised vs not, output frames 0..1100: joints %.2g rad, root %.2g m, root rotation %.2g\n", dj, dp, dr);
  EXPECT_LE(dj, 1e-9);
  EXPECT_LE(dp, 1e-9);
  EXPECT_LE(dr, 1e-9);
}

}  // namespace
