// Heading / origin canonicalisation per response (input_frame.canonicalize, the paper's
// "canonicalized by aligning its initial heading and horizontal origin before retargeting"),
// and the one G1 standing pose (output.standing_pose "g1_default").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/motion/rotation.h"
#include "sh/retarget/human.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"

namespace {

using sh::motion::RowMatrixXd;
using sh::retarget::RetargetConfig;
using sh::retarget::Retargeter;
using sh::retarget::RobotMotion;

const sh::robot::RobotModel& g1() { return sh::robot::g1_model(); }

// A synthetic speaker who turns and wanders: the root yaws (about SMPL-X's vertical +Y) by
// up to 0.3 rad around 0.7 rad, sways and drifts; small sinusoids on the other body joints.
struct Clip {
  RowMatrixXd poses, trans;
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(10);
};
Clip turning_clip(int T) {
  Clip s;
  s.poses = RowMatrixXd::Zero(T, 165);
  s.trans = RowMatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) {
    const double x = t / 30.0;
    for (int j = 1; j < 22; ++j) {
      for (int c = 0; c < 3; ++c) s.poses(t, 3 * j + c) = 0.12 * std::sin(1.1 * x * (1 + 0.1 * j) + c + j);
    }
    s.poses(t, 3 * 16 + 2) = -1.1;  // arms down from the T pose
    s.poses(t, 3 * 17 + 2) = 1.1;
    const Eigen::Matrix3d root = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, 0.7 + 0.3 * std::sin(0.8 * x), 0)) *
                                 sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0.05 * std::sin(x), 0, 0.03));
    s.poses.row(t).head<3>() = sh::motion::matrix_to_axis_angle(root).transpose();
    s.trans(t, 0) = 0.8 + 0.05 * std::sin(x);
    s.trans(t, 1) = 1.3;
    s.trans(t, 2) = -1.5 + 0.04 * x;
  }
  s.betas[0] = 0.4;
  return s;
}

// The same motion turned by `yaw` about SMPL-X's vertical (+Y) and shifted by (dx, dz) on the
// floor: global orientation R_0' = Ry R_0, translation t' = Ry t + (dx, 0, dz). Every joint
// then moves rigidly by a yaw about a vertical axis and a horizontal shift.
Clip turned(const Clip& c, double yaw, double dx, double dz) {
  Clip o = c;
  const Eigen::Matrix3d Ry = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, yaw, 0));
  for (Eigen::Index t = 0; t < c.poses.rows(); ++t) {
    const Eigen::Vector3d aa = c.poses.row(t).head<3>().transpose();
    o.poses.row(t).head<3>() = sh::motion::matrix_to_axis_angle(Ry * sh::motion::axis_angle_to_matrix(aa)).transpose();
    o.trans.row(t) = (Ry * c.trans.row(t).transpose() + Eigen::Vector3d(dx, 0, dz)).transpose();
  }
  return o;
}

// One response through one Retargeter (whole, or in chunks of `chunk` frames).
struct Response {
  std::unique_ptr<Retargeter> r;
  RobotMotion m;
};
Response run(const Clip& s, const RetargetConfig& c, int chunk = 0) {
  Response out;
  out.r = std::make_unique<Retargeter>(g1(), sh::body::standin_body(), s.betas, c, 30.0);
  const int T = static_cast<int>(s.poses.rows());
  const int step = chunk > 0 ? chunk : T;
  for (int i = 0; i < T; i += step) {
    const int n = std::min(step, T - i);
    out.r->push(s.poses.middleRows(i, n), s.trans.middleRows(i, n), &out.m);
  }
  out.r->finish(&out.m);
  return out;
}

struct Diff {
  double joints = 0, velocities = 0, root = 0, quat = 0;
};
Diff diff(const RobotMotion& a, const RobotMotion& b) {
  EXPECT_EQ(a.size(), b.size());
  Diff d;
  for (int t = 0; t < std::min(a.size(), b.size()); ++t) {
    d.joints = std::max(d.joints, (a.frames[t].dof_pos - b.frames[t].dof_pos).cwiseAbs().maxCoeff());
    d.velocities = std::max(d.velocities, (a.frames[t].dof_vel - b.frames[t].dof_vel).cwiseAbs().maxCoeff());
    d.root = std::max(d.root, (a.frames[t].root_pos - b.frames[t].root_pos).cwiseAbs().maxCoeff());
    d.quat = std::max(d.quat, (a.frames[t].root_rot - b.frames[t].root_rot).cwiseAbs().maxCoeff());
  }
  return d;
}

double heading(const sh::motion::Quat& q) {
  const Eigen::Matrix3d R = sh::motion::quat_to_matrix(q);
  return std::atan2(R(1, 0), R(0, 0));
}

// The old (pre-canonicalisation) standing pose numbers, unitree_rl_gym's legs.
const char* kOldStanding =
    R"(output.standing_pose={"left_hip_pitch_joint": -0.1, "right_hip_pitch_joint": -0.1,
       "left_knee_joint": 0.3, "right_knee_joint": 0.3,
       "left_ankle_pitch_joint": -0.2, "right_ankle_pitch_joint": -0.2,
       "left_shoulder_pitch_joint": 0.2, "right_shoulder_pitch_joint": 0.2,
       "left_shoulder_roll_joint": 0.2, "right_shoulder_roll_joint": -0.2,
       "left_elbow_joint": 0.6, "right_elbow_joint": 0.6})";

TEST(Canonical, OnByDefault) {
  const auto c = sh::retarget::load_config();
  EXPECT_TRUE(c.canonicalize);
  EXPECT_TRUE(c.json["input_frame"]["canonicalize"].get<bool>());
  EXPECT_FALSE(sh::retarget::load_config({}, {"input_frame.canonicalize=false"}).canonicalize);
  try {
    sh::retarget::load_config({}, {"input_frame.canonicalize=3"});
    ADD_FAILURE() << "accepted";
  } catch (const sh::Error& e) {
    EXPECT_NE(std::string(e.what()).find("input_frame.canonicalize"), std::string::npos) << e.what();
  }
}

TEST(Canonical, TurnedAndShiftedClipRetargetsTheSame) {
  const Clip a = turning_clip(150);
  const auto c = sh::retarget::load_config();
  const RobotMotion ra = run(a, c).m;
  for (const auto& [yaw, dx, dz] : {std::tuple{1.234, 2.5, -3.0}, std::tuple{-2.9, -0.4, 7.0}, std::tuple{3.1, 0.0, 0.0}}) {
    const Clip b = turned(a, yaw, dx, dz);
    const RobotMotion rb = run(b, c, 37).m;  // chunked too: the transform is fixed by the first frame
    const Diff d = diff(ra, rb);
    std::printf("turned %.3f rad, shifted (%.1f, %.1f) m: joints %.2g rad, velocities %.2g rad/s, root %.2g m, quat %.2g\n",
                yaw, dx, dz, d.joints, d.velocities, d.root, d.quat);
    EXPECT_LE(d.joints, 1e-6);
    EXPECT_LE(d.velocities, 1e-6);
    EXPECT_LE(d.root, 1e-6);
    EXPECT_LE(d.quat, 1e-6);
  }
}

TEST(Canonical, FirstFrameAtTheOriginFacingX) {
  const Clip s = turned(turning_clip(60), 0.9, 1.7, -2.2);
  const auto& body = sh::body::standin_body();
  const auto c = sh::retarget::load_config();
  // The human side: the first frame's pelvis target at (0, 0, z) with the unchanged height,
  // its forward axis (the pelvis target's x, i.e. SMPL-X's +Z through rot_offset) along +X.
  sh::retarget::HumanTargets on(body, s.betas, c), off(body, s.betas, c);
  const Eigen::Vector3d tr0 = s.trans.row(0).transpose();
  const double yaw = on.canonicalize_from(s.poses.row(0).data(), tr0);
  EXPECT_TRUE(on.canonical());
  EXPECT_FALSE(off.canonical());
  sh::retarget::TargetFrame t_on, t_off;
  on.compute(s.poses.row(0).data(), tr0, &t_on);
  off.compute(s.poses.row(0).data(), tr0, &t_off);
  ASSERT_EQ(c.match[0].robot_body, "pelvis");
  EXPECT_LE(t_on.pos[0].head<2>().norm(), 1e-12);
  EXPECT_EQ(t_on.pos[0].z(), t_off.pos[0].z());  // height untouched, bit for bit
  EXPECT_NEAR(std::atan2(t_on.rot[0](1, 0), t_on.rot[0](0, 0)), 0.0, 1e-12);
  // The removed heading is the uncanonicalised pelvis target's, and o0 its scaled-back origin.
  EXPECT_NEAR(yaw, std::atan2(t_off.rot[0](1, 0), t_off.rot[0](0, 0)), 1e-12);
  EXPECT_LE((on.canonical_origin().head<2>() * c.match[0].scale * on.ratio() - t_off.pos[0].head<2>()).norm(), 1e-12);
  // Every target of the frame moves rigidly: same distances, same heights.
  for (size_t i = 0; i < t_on.pos.size(); ++i) {
    EXPECT_NEAR(t_on.pos[i].z(), t_off.pos[i].z(), 1e-12) << c.match[i].robot_body;
    EXPECT_NEAR((t_on.pos[i] - t_on.pos[0]).norm(), (t_off.pos[i] - t_off.pos[0]).norm(), 1e-12);
  }
  on.clear_canonical();
  on.compute(s.poses.row(0).data(), tr0, &t_on);
  EXPECT_EQ(t_on.pos[0], t_off.pos[0]);

  // The robot side. Straight from the IK (no smoothing, no transitions) the first frame's root
  // is at the pelvis target up to the IK's compromise with the other 13 targets (here about
  // 1 mm and 0.04 rad: the pelvis orientation weighs 10 / 5 against, e.g., the toes' 10 / 50
  // and the torso's 10 / 10); through the default pipeline the
  // first output frame is the standing pose under the first smoothed frame (a centred
  // Gaussian over the first 5 frames), so it is within the first 80 ms of motion of that.
  const auto raw = sh::retarget::load_config({}, {"output.smoothing.type=none", "output.transitions.enabled=false",
                                                  "output.velocity_clamp.enabled=false"});
  const Response rr = run(s, raw);
  const RobotMotion& m_raw = rr.m;
  const auto& ik0 = rr.r->ik_records().front();
  std::printf("IK frame 0: root (%.2g, %.2g) m, heading %.2g rad; pelvis target error %.2g m\n", ik0.pose.base_pos.x(),
              ik0.pose.base_pos.y(), heading(ik0.pose.base_quat), ik0.stats.pos_error[0]);
  EXPECT_LE(ik0.pose.base_pos.head<2>().norm(), 0.01);
  EXPECT_LE(std::abs(heading(ik0.pose.base_quat)), 0.1);
  EXPECT_LE((m_raw.frames[0].root_pos - ik0.pose.base_pos).head<2>().norm(), 1e-12);
  const RobotMotion m = run(s, c).m;
  const auto& f0 = m.frames.front();
  std::printf("output frame 0: root (%.3g, %.3g, %.3f) m, heading %.3g rad\n", f0.root_pos.x(), f0.root_pos.y(),
              f0.root_pos.z(), heading(f0.root_rot));
  EXPECT_LE(f0.root_pos.head<2>().norm(), 0.01);
  EXPECT_LE(std::abs(heading(f0.root_rot)), 0.1);
  // Without canonicalisation the robot starts where the (scaled) human stood, facing its way.
  const RobotMotion m_off = run(s, sh::retarget::load_config({}, {"input_frame.canonicalize=false"})).m;
  EXPECT_GT(m_off.frames.front().root_pos.head<2>().norm(), 0.5);
  EXPECT_GT(std::abs(heading(m_off.frames.front().root_rot)), 0.5);
}

TEST(Canonical, EachResponseIsCanonicalisedFromItsOwnFirstFrame) {
  // Two responses of one conversation, the second starting where the speaker has turned and
  // walked to: each Retargeter (one response) starts at the origin facing +X.
  const Clip whole = turning_clip(120);
  Clip first, second;
  first.poses = whole.poses.topRows(60);
  first.trans = whole.trans.topRows(60);
  second.poses = whole.poses.bottomRows(60);
  second.trans = whole.trans.bottomRows(60);
  const Clip second_turned = turned(second, -1.0, 3.0, 1.0);
  const auto c = sh::retarget::load_config();
  const Response r1 = run(first, c), r2 = run(second, c);
  EXPECT_GT((r1.r->human().canonical_origin() - r2.r->human().canonical_origin()).norm(), 1e-3);
  EXPECT_GT(std::abs(r1.r->human().canonical_yaw() - r2.r->human().canonical_yaw()), 1e-3);
  for (const Response* r : {&r1, &r2}) {
    const auto& f0 = r->r->ik_records().front().pose;
    EXPECT_LE(f0.base_pos.head<2>().norm(), 0.01);
    EXPECT_LE(std::abs(heading(f0.base_quat)), 0.1);
  }
  const Diff d = diff(r2.m, run(second_turned, c).m);
  EXPECT_LE(d.joints, 1e-6);
  EXPECT_LE(d.root, 1e-6);
  EXPECT_LE(d.quat, 1e-6);
}

TEST(Canonical, OffKeepsTheOldBehaviour) {
  // Off: the problem is the clip's world one, so a turned, shifted clip gives the same joints
  // (the IK is yaw-equivariant with the base seeded at the target) and a root trajectory turned
  // by the same yaw (about +Z) and shifted by the scaled shift of the pelvis, the root being
  // scaled about the world origin. (t' = Ry t + d moves the pelvis J0 + t to
  // Ry (J0 + t) + (J0 - Ry J0) + d, J0 its shaped rest position.)
  const Clip a = turning_clip(90);
  const double yaw = 0.8, dx = 0.6, dz = -0.9;
  const Clip b = turned(a, yaw, dx, dz);
  const auto c = sh::retarget::load_config({}, {"input_frame.canonicalize=false"});
  const Response run_a = run(a, c);
  const RobotMotion& ra = run_a.m;
  const double s_root = c.match[0].scale * run_a.r->human().ratio();
  EXPECT_FALSE(run_a.r->human().canonical());
  const RobotMotion rb = run(b, c).m;
  ASSERT_EQ(ra.size(), rb.size());
  const Eigen::Matrix3d C = sh::retarget::input_rotation(true);
  const Eigen::Matrix3d Rz = C * sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, yaw, 0)) * C.transpose();
  const Eigen::Vector3d J0 = sh::body::shaped_joints(sh::body::standin_body(), a.betas).row(0).transpose();
  const Eigen::Matrix3d Ry = sh::motion::axis_angle_to_matrix(Eigen::Vector3d(0, yaw, 0));
  const Eigen::Vector3d shift = s_root * (C * (J0 - Ry * J0 + Eigen::Vector3d(dx, 0, dz)));
  double dj = 0, dp = 0, dq = 0;
  for (int t = 0; t < ra.size(); ++t) {
    dj = std::max(dj, (ra.frames[t].dof_pos - rb.frames[t].dof_pos).cwiseAbs().maxCoeff());
    dp = std::max(dp, (Rz * ra.frames[t].root_pos + shift - rb.frames[t].root_pos).cwiseAbs().maxCoeff());
    const Eigen::Matrix3d Ra = sh::motion::quat_to_matrix(ra.frames[t].root_rot);
    dq = std::max(dq, (Rz * Ra - sh::motion::quat_to_matrix(rb.frames[t].root_rot)).cwiseAbs().maxCoeff());
  }
  std::printf("canonicalize off, turned clip: joints %.2g rad, root %.2g m, root rotation %.2g\n", dj, dp, dq);
  EXPECT_LE(dj, 1e-6);
  EXPECT_LE(dp, 1e-6);
  EXPECT_LE(dq, 1e-6);
  // And the human targets are the uncanonicalised ones, exactly.
  sh::retarget::HumanTargets ht(sh::body::standin_body(), a.betas, c);
  sh::retarget::TargetFrame t0;
  ht.compute(a.poses.row(0).data(), a.trans.row(0).transpose(), &t0);
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Matrix3d> R;
  ht.joints_z_up(a.poses.row(0).data(), a.trans.row(0).transpose(), &p, &R);
  EXPECT_EQ(t0.pos[0], s_root * p[0]);
  EXPECT_LE((p[0] - C * (J0 + a.trans.row(0).transpose())).norm(), 1e-12);
}

// ---- The one standing pose.

TEST(StandingPose, G1DefaultPoseIsSonicsInTheModelsJointOrder) {
  const Eigen::VectorXd q = sh::robot::g1_default_pose(g1());
  ASSERT_EQ(q.size(), 29);
  Eigen::VectorXd expect(29);
  expect << -0.312, 0, 0, 0.669, -0.363, 0,  // left leg: hip pitch, roll, yaw, knee, ankle pitch, roll
      -0.312, 0, 0, 0.669, -0.363, 0,        // right leg
      0, 0, 0,                               // waist yaw, roll, pitch
      0.2, 0.2, 0, 0.6, 0, 0, 0,             // left arm: shoulder pitch, roll, yaw, elbow, wrist roll, pitch, yaw
      0.2, -0.2, 0, 0.6, 0, 0, 0;            // right arm
  EXPECT_EQ(q, expect);
  // Any joint order: values follow the names.
  sh::robot::RobotModel reversed = g1();
  std::reverse(reversed.joints.begin(), reversed.joints.end());
  const Eigen::VectorXd qr = sh::robot::g1_default_pose(reversed);
  for (int j = 0; j < 29; ++j) EXPECT_EQ(qr[j], q[g1().joint_index(reversed.joints[j].name)]) << j;
  // An unknown joint is named.
  sh::robot::RobotModel odd = g1();
  odd.joints[5].name = "tail_joint";
  try {
    sh::robot::g1_default_pose(odd);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tail_joint"), std::string::npos) << e.what();
  }
}

TEST(StandingPose, RetargeterUsesTheG1DefaultPoseByDefault) {
  const auto c = sh::retarget::load_config();
  EXPECT_TRUE(c.standing_pose_g1_default);
  EXPECT_TRUE(c.standing_pose.empty());
  EXPECT_EQ(c.json["output"]["standing_pose"], "g1_default");
  const Eigen::VectorXd q0 = sh::robot::g1_default_pose(g1());
  EXPECT_EQ(sh::retarget::standing_joints(g1(), c), q0);
  const Clip s = turning_clip(30);
  const Response rr = run(s, c);
  const RobotMotion& m = rr.m;
  EXPECT_EQ(rr.r->standing_joints(), q0);  // inside the IK limits: not clamped
  EXPECT_EQ(rr.r->standing_pose(m.frames[10]).dof_pos, q0);
  EXPECT_EQ(m.frames.front().dof_pos, q0);                                // transition in from it
  EXPECT_LE((m.frames.back().dof_pos - q0).cwiseAbs().maxCoeff(), 1e-2);  // and back to it
}

TEST(StandingPose, ExplicitAnglesStillWork) {
  const auto dir = sh::testing::temp_dir("retarget_standing");
  const auto file = dir / "mine.json";
  std::ofstream(file) << R"({"output": {"standing_pose": {"left_knee_joint": 0.3, "right_knee_joint": 0.25}}})";
  const auto c = sh::retarget::load_config(file);
  EXPECT_FALSE(c.standing_pose_g1_default);
  ASSERT_EQ(c.standing_pose.size(), 2u);  // the object replaces "g1_default"; other joints 0
  Eigen::VectorXd expect = Eigen::VectorXd::Zero(29);
  expect[g1().joint_index("left_knee_joint")] = 0.3;
  expect[g1().joint_index("right_knee_joint")] = 0.25;
  EXPECT_EQ(sh::retarget::standing_joints(g1(), c), expect);
  Retargeter r(g1(), sh::body::standin_body(), Eigen::VectorXd::Zero(10), c, 30.0);
  EXPECT_EQ(r.standing_joints(), expect);
  // --set gives it back.
  EXPECT_TRUE(sh::retarget::load_config(file, {"output.standing_pose=g1_default"}).standing_pose_g1_default);
  // Bad values are named.
  auto expect_error = [](const std::vector<std::string>& set, const std::string& needle) {
    try {
      const auto cfg = sh::retarget::load_config({}, set);
      Retargeter bad(g1(), sh::body::standin_body(), Eigen::VectorXd::Zero(10), cfg, 30.0);
      ADD_FAILURE() << set.front() << " was accepted";
    } catch (const sh::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error({"output.standing_pose=sonic"}, "output.standing_pose");
  expect_error({"output.standing_pose=[0.1]"}, "output.standing_pose");
  expect_error({R"(output.standing_pose={"left_tail_joint": 0.1})"}, "left_tail_joint");
  // "g1_default" on a robot with a joint the G1 has not: the config key and the joint named.
  sh::robot::RobotModel odd = g1();
  odd.joints[3].name = "extra_joint";
  try {
    sh::retarget::standing_joints(odd, sh::retarget::load_config());
    ADD_FAILURE() << "accepted";
  } catch (const sh::Error& e) {
    EXPECT_NE(std::string(e.what()).find("g1_default"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("extra_joint"), std::string::npos) << e.what();
  }
  // The old numbers as a user config.
  const auto old = sh::retarget::load_config({}, {kOldStanding});
  EXPECT_EQ(sh::retarget::standing_joints(g1(), old)[g1().joint_index("left_knee_joint")], 0.3);
}

}  // namespace
