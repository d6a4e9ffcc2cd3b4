// MJCF text for MuJoCo 2.2.2 (Debian's libmujoco-dev), built from a RobotModel or adapted from
// the official file.
//
// MuJoCo 2.2.2 has no load-from-string call and rejects MJCF written for MuJoCo >= 3
// (stack-feasibility.md 3); both paths give text that Simulator loads through MuJoCo's VFS.
#pragma once

#include <filesystem>
#include <string>

#include "sh/robot/model.h"

struct mjModel_;

namespace sh::sim {

struct MjcfOptions {
  double timestep = 0.002;     // physics step [s]
  double joint_damping = 0.05; // passive joint damping [N m s / rad] (unitree_mujoco's value)
  double floor_friction = 1.0; // sliding friction of the floor (MuJoCo combines by max)
  bool floor = true;
};

// A complete MJCF: floor plane, the body tree with inertials, hinge joints (range, armature
// from the model, passive damping), the model's collision primitives (capsules, boxes,
// spheres, cylinders; they collide with the floor only) and sites. Massless welded bodies with
// nothing on them (GMR's toe dummies) are left out. No actuators: Simulator applies the PD
// torques itself (as a motor driver does). Throws std::invalid_argument for a model MuJoCo
// cannot simulate (a moving body without mass).
std::string mjcf_from_model(const robot::RobotModel& model, const MjcfOptions& options = {});

// The official G1 MJCF file made loadable by 2.2.2 (robot::adapt_mjcf_for_mujoco222, mesh
// folder made absolute) with a floor plane added to its worldbody. Throws sh::Error naming the
// file if it is missing or malformed.
std::string adapt_official_mjcf(const std::filesystem::path& path, const MjcfOptions& options = {});

// Loads MJCF text with MuJoCo 2.2.2, through its virtual file system (2.2.2 has no
// load-from-string call). The caller owns the model (mj_deleteModel). Throws sh::Error naming
// `what` with MuJoCo's message when it is rejected.
mjModel_* load_mjcf_text(const std::string& text, const std::string& what);

}  // namespace sh::sim
