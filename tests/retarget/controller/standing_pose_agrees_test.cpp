// The retargeter's fallback standing pose is the controller's default pose, exactly: both come
// from sh::robot::g1_default_pose (one definition). A test binary of its own because it links
// lib/control (and with it lib/sim), which test_retarget does not need.
#include <cmath>

#include <gtest/gtest.h>

#include "sh/body/model.h"
#include "sh/control/g1_gains.h"
#include "sh/retarget/config.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"
#include "sh/robot/load.h"
#include "sh/testing/testing.h"

namespace {

void expect_agree(const sh::robot::RobotModel& model) {
  const auto config = sh::retarget::load_config();
  const Eigen::VectorXd default_q = sh::control::g1_gains(model).default_q;
  sh::retarget::Retargeter r(model, sh::body::standin_body(), Eigen::VectorXd::Zero(10), config, 30.0);
  EXPECT_EQ(sh::retarget::standing_joints(model, config), default_q) << model.source;
  EXPECT_EQ(r.standing_joints(), default_q) << model.source;
  sh::retarget::RobotFrame ref;
  ref.root_pos = Eigen::Vector3d(0.3, -0.2, 0.8);
  ref.root_rot = sh::motion::Quat(std::cos(0.2), 0, 0, std::sin(0.2));
  ref.dof_pos = Eigen::VectorXd::Zero(model.nq());
  EXPECT_EQ(r.standing_pose(ref).dof_pos, default_q) << model.source;
  EXPECT_EQ(default_q, sh::robot::g1_default_pose(model));

  // A short clip starts on it (transition in) and, with transitions of any length, the first
  // output frame is it bit for bit.
  sh::motion::RowMatrixXd poses = sh::motion::RowMatrixXd::Zero(20, 165), trans = sh::motion::RowMatrixXd::Zero(20, 3);
  for (int t = 0; t < 20; ++t) {
    poses(t, 3 * 16 + 2) = -1.1;
    poses(t, 3 * 17 + 2) = 1.1;
    poses(t, 3 * 18 + 1) = 0.3 * std::sin(t / 5.0);
    trans(t, 1) = 1.3;
  }
  sh::retarget::RobotMotion m;
  r.push(poses, trans, &m);
  r.finish(&m);
  ASSERT_GT(m.size(), 0);
  EXPECT_EQ(m.frames.front().dof_pos, default_q) << model.source;
}

TEST(StandingPose, RetargeterStandingPoseIsTheControllersDefaultPose) {
  expect_agree(sh::robot::g1_model());
}

TEST(StandingPose, AgreesOnTheOfficialMjcfToo) {
  SH_REQUIRE_SHARED(mjcf, "robots/unitree_g1/g1_29dof_rev_1_0.xml");
  expect_agree(sh::robot::load_robot(mjcf.string()));
}

}  // namespace
