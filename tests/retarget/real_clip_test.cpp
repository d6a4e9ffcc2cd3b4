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
  Eigen::VectorXd stand = Eigen::VectorXd::Zero(29);
  for (const auto& [name, v] : cfg.standing_pose) stand[g1().joint_index(name)] = v;
  EXPECT_LE((m.frames.front().dof_pos - stand).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((m.frames.back().dof_pos - stand).cwiseAbs().maxCoeff(), 1e-2);
  // Half a second in, the motion itself (not the standing pose) is playing.
  EXPECT_GT((m.frames[40].dof_pos - stand).cwiseAbs().maxCoeff(), 0.05);
}

}  // namespace
