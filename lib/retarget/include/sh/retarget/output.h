// Writing retargeted motion and measuring it.
//
// npz (np.savez_compressed): fps <f8 scalar, root_pos <f8 (T,3), root_rot <f8 (T,4) w x y z,
// dof_pos <f8 (T,nq) and dof_vel <f8 (T,nq) in hardware (motor) order, joint_names <U (nq,),
// hardware_to_isaaclab <i4 (nq,) (IsaacLab position of each hardware joint; absent when the
// model has no IsaacLab map). GMR's pkl stores root_rot x y z w; this file does not.
// CSV: a header row, then per frame: frame, time_s, root x y z, root qw qx qy qz, the nq joint
// positions, the nq joint velocities (columns named <joint> and <joint>_vel).
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "sh/retarget/collision.h"
#include "sh/retarget/config.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/model.h"

namespace sh::retarget {

void write_motion_npz(const std::filesystem::path& path, const RobotMotion& motion, const robot::RobotModel& model);
void write_motion_csv(const std::filesystem::path& path, const RobotMotion& motion, const robot::RobotModel& model);
// {"hardware_order": [names], "isaaclab_order": [names], "hardware_to_isaaclab": [...],
//  "isaaclab_to_hardware": [...]} (the last three absent without an IsaacLab map).
nlohmann::json joint_map_json(const robot::RobotModel& model);

// The per-clip report entry: position / orientation error per matched body (IK frames, after
// scaling), IK solves per frame, smallest joint-limit margin (hardware and IK limits), lowest
// foot point, largest |joint velocity| / limit, frames in self-collision (output frames; skipped
// when `collision` is null), speed.
nlohmann::json clip_metrics(const robot::RobotModel& model, const RetargetConfig& config,
                            const ClipResult& result, SelfCollision* collision);

}  // namespace sh::retarget
