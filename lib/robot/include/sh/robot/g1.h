// The built-in Unitree G1 29-DoF (g1_29dof_rev_1_0): kinematics, limits, masses and inertias
// transcribed from the official MJCF (unitree_ros, BSD-3-Clause) by
// lib/robot/scripts/derive_g1.py, velocity limits from the official URDF, armatures from the
// motor classes (robot-side.md 3.2), and collision capsules / boxes / spheres fitted to the
// official meshes. No download needed.
//
// Bodies: the 30 of the MJCF (pelvis first, in MuJoCo order) then GMR's welded dummy bodies
// left_toe_link / right_toe_link at (0.1, 0, -0.02) in the ankle roll links. Sites:
// imu_in_pelvis, imu_in_torso. Joints: hardware (DDS motor index) order.
#pragma once

#include <array>

#include <Eigen/Core>

#include "sh/robot/model.h"

namespace sh::robot {

inline constexpr int kG1NumJoints = 29;

// Joint names in hardware order.
extern const std::array<const char*, kG1NumJoints> kG1JointNames;

// kG1HardwareToIsaacLab[h] = IsaacLab (policy) position of hardware joint h;
// kG1IsaacLabToHardware[i] = hardware index of IsaacLab joint i. (SONIC's policy_parameters.hpp
// calls the first `isaaclab_to_mujoco` and the second `mujoco_to_isaaclab`.)
extern const std::array<int, kG1NumJoints> kG1HardwareToIsaacLab;
extern const std::array<int, kG1NumJoints> kG1IsaacLabToHardware;

// The feet: the ankle-roll links (left, right) each carry the official four 5 mm contact
// spheres; kG1FootContacts are their lowest points and kG1SoleCentre the point between them at
// the sole, in the ankle-roll frame (robot-side.md 2.1).
inline constexpr int kG1FootContactsPerFoot = 4;
extern const std::array<const char*, 2> kG1FootBodies;
extern const std::array<Eigen::Vector3d, kG1FootContactsPerFoot> kG1FootContacts;
extern const Eigen::Vector3d kG1SoleCentre;

// The built-in model (built once, thread-safe).
const RobotModel& g1_model();

// The G1's default standing pose, SONIC's (robot-side.md 3.2), the one definition in the
// toolkit: the controller's default_q (sh::control::g1_gains) and the retargeter's fallback
// standing pose (config output.standing_pose "g1_default") both come from here. Per side:
// hip pitch -0.312, knee 0.669, ankle pitch -0.363, shoulder pitch 0.2, shoulder roll +-0.2
// (+ left), elbow 0.6 rad; every other joint (hip roll / yaw, ankle roll, waist, shoulder
// yaw, wrists) 0. For a model whose joints carry the G1's 29 names (any order): the values
// in the model's joint order. Throws std::invalid_argument naming a joint the G1 has not.
Eigen::VectorXd g1_default_pose(const RobotModel& model);

// Joint vectors between hardware order and IsaacLab order, for any model with isaaclab_index
// (throws std::invalid_argument if it has none or the size is wrong).
Eigen::VectorXd to_isaaclab(const RobotModel& model, const Eigen::VectorXd& q_hardware);
Eigen::VectorXd from_isaaclab(const RobotModel& model, const Eigen::VectorXd& q_isaaclab);

}  // namespace sh::robot
