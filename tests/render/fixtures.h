// Small motions for the render tests: a standing stand-in human and the built-in G1.
#pragma once

#include <cmath>

#include "sh/motion/clip.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/model.h"

namespace sh::testing::render {

// T frames at `fps` of a standing pose, arms down, (BEAT2 root height 1.30 m puts the stand-in's soles on
// the floor) whose left arm swings, and whose pelvis turns a little.
inline motion::Clip standing_clip(int frames, double fps = 30.0, const std::string& id = "1_test_0_1_1") {
  motion::Clip c;
  c.id = id;
  c.fps = fps;
  c.poses = motion::RowMatrixXd::Zero(frames, motion::kPoseDims);
  c.trans = motion::RowMatrixXd::Zero(frames, 3);
  c.betas = Eigen::VectorXd::Zero(10);
  for (int k = 0; k < frames; ++k) {
    const double t = k / fps;
    c.trans(k, 1) = 1.30;
    c.trans(k, 0) = 0.05 * std::sin(t);
    c.poses(k, 3 * 16 + 2) = -1.2 + 0.3 * std::sin(3 * t);  // left arm down and swinging
    c.poses(k, 3 * 17 + 2) = 1.2;                             // right arm down
    c.poses(k, 3 * 18 + 1) = 0.6 * std::sin(2 * t);         // left elbow about y
    c.poses(k, 1) = 0.2 * std::sin(t);                       // pelvis yaw
  }
  return c;
}

// The built-in G1 standing at its initial base pose with elbows and shoulders moving.
inline retarget::RobotMotion standing_robot(const robot::RobotModel& model, int frames, double fps = 50.0) {
  retarget::RobotMotion m;
  m.fps = fps;
  for (int k = 0; k < frames; ++k) {
    const double t = k / fps;
    retarget::RobotFrame f;
    f.root_pos = model.base_pos0;
    f.root_rot = model.base_quat0;
    f.dof_pos = Eigen::VectorXd::Zero(model.nq());
    f.dof_vel = Eigen::VectorXd::Zero(model.nq());
    for (int j = 0; j < model.nq(); ++j) {
      const std::string& n = model.joints[j].name;
      if (n.find("elbow") != std::string::npos) f.dof_pos[j] = 0.6 + 0.4 * std::sin(2 * t);
      if (n.find("shoulder_roll") != std::string::npos) f.dof_pos[j] = (n[0] == 'l' ? 1 : -1) * 0.3;
    }
    m.frames.push_back(f);
  }
  return m;
}

}  // namespace sh::testing::render
