// Reference motions made for the tests: the standing pose with arm (and waist) sinusoids at
// 50 Hz, in the retargeter's npz layout.
#pragma once

#include <filesystem>

#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/robot/model.h"

namespace sh::control::testing {

// `seconds` of the default pose plus sinusoids on shoulders, elbows, wrists (amplitude `amp`
// rad, 0.3-0.8 Hz) and a small waist yaw; legs stay at the standing pose.
ReferenceMotion arm_motion(const JointGains& gains, double seconds, double amp = 0.4, double fps = 50.0);

// Writes the npz as lib/retarget does (fps, root_pos, root_rot, dof_pos, dof_vel,
// joint_names), optionally with the columns in another joint order.
void write_reference(const std::filesystem::path& path, const ReferenceMotion& m, const robot::RobotModel& model,
                     const std::vector<int>& column_to_joint = {});

// The real BEAT2 clip at `clip` retargeted to the built-in G1 (as `socialhumanoid retarget`
// does) and read back through its npz in `dir`, as the sim tool reads it.
ReferenceMotion retargeted_beat2(const std::filesystem::path& clip, const std::filesystem::path& dir);

}  // namespace sh::control::testing
