// The online retargeter: any chunking gives the whole-clip result, resampling and smoothing
// by frame index, bad chunks rejected before anything is consumed.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "sh/body/model.h"
#include "sh/motion/resample.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace {

using sh::motion::RowMatrixXd;
using sh::retarget::Retargeter;
using sh::retarget::RobotMotion;

// A smooth synthetic speaker: small sinusoids on the body joints, standing on BEAT2's floor.
struct Synthetic {
  RowMatrixXd poses, trans;
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(10);
};
Synthetic synthetic(int T) {
  Synthetic s;
  s.poses = RowMatrixXd::Zero(T, 165);
  s.trans = RowMatrixXd::Zero(T, 3);
  for (int t = 0; t < T; ++t) {
    const double x = t / 30.0;
    for (int j = 1; j < 22; ++j) {
      for (int c = 0; c < 3; ++c) s.poses(t, 3 * j + c) = 0.15 * std::sin(1.3 * x * (1 + 0.1 * j) + c + j);
    }
    s.poses(t, 3 * 16 + 2) = -1.1;  // arms down from the T pose
    s.poses(t, 3 * 17 + 2) = 1.1;
    s.trans(t, 0) = 0.02 * std::sin(x);
    s.trans(t, 1) = 1.3;
    s.trans(t, 2) = 0.01 * x;
  }
  return s;
}

RobotMotion run(const Synthetic& s, const sh::retarget::RetargetConfig& c, int chunk) {
  Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), s.betas, c, 30.0);
  RobotMotion out;
  const int T = static_cast<int>(s.poses.rows());
  for (int i = 0; i < T; i += chunk) {
    const int n = std::min(chunk, T - i);
    r.push(s.poses.middleRows(i, n), s.trans.middleRows(i, n), &out);
  }
  r.finish(&out);
  return out;
}

double max_diff(const RobotMotion& a, const RobotMotion& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0;
  for (int t = 0; t < std::min(a.size(), b.size()); ++t) {
    d = std::max(d, (a.frames[t].dof_pos - b.frames[t].dof_pos).cwiseAbs().maxCoeff());
    d = std::max(d, (a.frames[t].dof_vel - b.frames[t].dof_vel).cwiseAbs().maxCoeff());
    d = std::max(d, (a.frames[t].root_pos - b.frames[t].root_pos).cwiseAbs().maxCoeff());
    d = std::max(d, (a.frames[t].root_rot - b.frames[t].root_rot).cwiseAbs().maxCoeff());
  }
  return d;
}

TEST(Online, AnyChunkingEqualsTheWholeClip) {
  const Synthetic s = synthetic(200);
  for (const char* smoothing : {"gaussian", "ema", "none"}) {
    const auto c = sh::retarget::load_config({}, {std::string("output.smoothing.type=") + smoothing});
    const RobotMotion whole = run(s, c, 200);
    for (int chunk : {1, 7, 64, 128}) EXPECT_LE(max_diff(whole, run(s, c, chunk)), 1e-12) << smoothing << " " << chunk;
  }
}

TEST(Online, OutputLagsByTheLookAheadUntilFinish) {
  const Synthetic s = synthetic(120);
  const auto c = sh::retarget::load_config();
  Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), s.betas, c, 30.0);
  RobotMotion out;
  r.push(s.poses.topRows(60), s.trans.topRows(60), &out);
  const int resampled = sh::motion::resampled_length(60, 30, 50);  // 99 frames available
  EXPECT_EQ(out.size(), resampled - (c.output.radius_frames + 1));
  r.push(s.poses.bottomRows(60), s.trans.bottomRows(60), &out);
  r.finish(&out);
  EXPECT_EQ(out.size(), sh::motion::resampled_length(120, 30, 50) + 50);
  EXPECT_THROW(r.push(s.poses.topRows(1), s.trans.topRows(1), &out), std::invalid_argument);
  EXPECT_THROW(r.finish(&out), std::invalid_argument);
}

TEST(Online, ResamplesByLerpAndSlerpOnTheInputFrames) {
  const Synthetic s = synthetic(31);
  const auto c = sh::retarget::load_config({}, {"output.smoothing.type=none", "output.transitions.enabled=false",
                                                "output.velocity_clamp.enabled=false", "output.floor.enabled=false"});
  Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), s.betas, c, 30.0);
  RobotMotion out;
  r.push(s.poses, s.trans, &out);
  r.finish(&out);
  const auto& ik = r.ik_records();
  ASSERT_EQ(ik.size(), 31u);
  ASSERT_EQ(out.size(), sh::motion::resampled_length(31, 30, 50));  // 51: 0 .. 1.0 s
  for (int k = 0; k < out.size(); k += 5) {  // 50 Hz frame k = 30 Hz frame 3k/5
    EXPECT_LE((out.frames[k].dof_pos - ik[3 * k / 5].pose.q).cwiseAbs().maxCoeff(), 1e-12) << k;
    EXPECT_LE((out.frames[k].root_pos - ik[3 * k / 5].pose.base_pos).norm(), 1e-12) << k;
  }
  // Frame 1 sits at 0.6 of the way from input frame 0 to 1.
  const Eigen::VectorXd expect = ik[0].pose.q + 0.6 * (ik[1].pose.q - ik[0].pose.q);
  EXPECT_LE((out.frames[1].dof_pos - expect).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Online, GaussianSmoothingRemovesJitterAndKeepsAConstantPose) {
  Synthetic s = synthetic(90);
  for (int t = 0; t < 90; ++t) s.poses(t, 3 * 18 + 1) += (t % 2 ? 0.08 : -0.08);  // elbow jitter
  auto rough = [](const RobotMotion& m) {
    double r = 0;
    for (int t = 1; t + 1 < m.size(); ++t) {
      r += (m.frames[t + 1].dof_pos - 2 * m.frames[t].dof_pos + m.frames[t - 1].dof_pos).squaredNorm();
    }
    return r;
  };
  const auto none = sh::retarget::load_config({}, {"output.smoothing.type=none", "output.velocity_clamp.enabled=false"});
  const auto gauss = sh::retarget::load_config({}, {"output.velocity_clamp.enabled=false"});
  EXPECT_LT(rough(run(s, gauss, 90)), 0.2 * rough(run(s, none, 90)));
}

TEST(Online, FloorModesKeepTheFeetOffTheFloorPlane) {
  Synthetic s = synthetic(150);
  for (int t = 0; t < 150; ++t) s.trans(t, 1) = 1.3 - 0.08 * std::sin(t / 20.0);  // the body bobs
  sh::robot::RobotData d = sh::robot::make_data(sh::robot::g1_model());
  for (const char* mode : {"per_frame", "first_frame"}) {
    const auto c = sh::retarget::load_config({}, {std::string("output.floor.mode=") + mode});
    Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), s.betas, c, 30.0);
    RobotMotion out;
    r.push(s.poses, s.trans, &out);
    r.finish(&out);
    double lo = 1e9, hi = -1e9;
    for (const auto& f : out.frames) {
      sh::robot::forward_kinematics(sh::robot::g1_model(), f.root_pos, f.root_rot, f.dof_pos, &d);
      const double z = sh::retarget::lowest_point(sh::robot::g1_model(), d, r.feet());
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
    EXPECT_GE(lo, -1e-9) << mode;
    if (std::string(mode) == "per_frame") EXPECT_LE(hi, 1e-9);
    else EXPECT_GT(hi, 0.01);  // one shift only: the feet follow the bobbing body up
  }
}

TEST(Online, VeryShortClips) {
  for (int T : {1, 2, 3}) {
    const Synthetic s = synthetic(T);
    for (const char* tr : {"true", "false"}) {
      const auto c = sh::retarget::load_config({}, {std::string("output.transitions.enabled=") + tr});
      const RobotMotion m = run(s, c, 1);
      const int expect = sh::motion::resampled_length(T, 30, 50) + (std::string(tr) == "true" ? 50 : 0);
      ASSERT_EQ(m.size(), expect) << T << " " << tr;
      for (const auto& f : m.frames) ASSERT_TRUE(f.dof_pos.allFinite() && f.dof_vel.allFinite() && f.root_pos.allFinite());
    }
  }
}

TEST(Online, RejectsBadChunksWithoutConsumingThem) {
  const Synthetic s = synthetic(10);
  const auto c = sh::retarget::load_config();
  Retargeter r(sh::robot::g1_model(), sh::body::standin_body(), s.betas, c, 30.0);
  RobotMotion out;
  RowMatrixXd bad = s.poses;
  bad(4, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(r.push(bad, s.trans, &out), std::invalid_argument);
  EXPECT_EQ(r.frames_in(), 0);
  EXPECT_THROW(r.push(s.poses.leftCols(100), s.trans, &out), std::invalid_argument);
  EXPECT_THROW(r.push(s.poses, s.trans.topRows(3), &out), std::invalid_argument);
  r.push(s.poses, s.trans, &out);
  EXPECT_EQ(r.frames_in(), 10);
}

}  // namespace
