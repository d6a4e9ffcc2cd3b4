// Motion export for animation tools: BVH (Blender, Maya, Unity, MotionBuilder) and GLB
// skeleton animation (through assimp's glTF 2 exporter), both skeleton only - the SMPL-X mesh is
// licensed and never written; and the robot trajectory as CSV. Plus the reader of the robot
// npz that `socialhumanoid retarget` writes.
//
// Skeleton: the 55 SMPL-X joints with the clip's shaped rest joints as offsets (betas through
// the body model), Y up, facing +Z, every rest orientation the identity (as SMPL-X), so a
// joint's BVH / GLB local rotation is exactly its SMPL-X axis-angle rotation (plus the mean
// hand when the model adds one).
#pragma once

#include <filesystem>

#include "sh/body/model.h"
#include "sh/motion/clip.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/model.h"

namespace sh::render {

struct BvhOptions {
  // Length units per metre: 1 (metres, Blender's default import scale) or 100 (centimetres,
  // what Maya, MotionBuilder and Unity's importers expect).
  double scale = 1.0;
};

// HIERARCHY: ROOT pelvis with CHANNELS 6 "Xposition Yposition Zposition Zrotation Xrotation
// Yrotation", every other joint CHANNELS 3 "Zrotation Xrotation Yrotation" (R = Rz Rx Ry, the
// order BVH readers compose channels in), End Site for the leaves. The root's OFFSET is its rest
// position and its position channels are absolute (rest + trans), which both conventions (the
// channels replace the offset, or Blender's subtraction of the rest head) read the same way.
// Angles in degrees with 6 decimals, unwrapped frame to frame (no 360-degree jumps). Atomic.
void write_bvh(const std::filesystem::path& path, const motion::Clip& clip, const body::BodyModel& body,
               const BvhOptions& options = {});

// Binary glTF 2 (.glb): a node tree of the 55 joints with rest translations, one animation
// with a rotation (and for the pelvis a translation) key per frame at t = k / fps. Atomic.
void write_glb(const std::filesystem::path& path, const motion::Clip& clip, const body::BodyModel& body);

// Reads the npz of `socialhumanoid retarget` (lib/retarget/output.h): fps, root_pos, root_rot
// (w x y z), dof_pos, optional dof_vel and joint_names (columns are put into the model's order by
// name). sh::Error "<file>: <problem>" for missing keys, wrong shapes, non-finite values, joint
// names that are not the model's.
retarget::RobotMotion read_robot_npz(const std::filesystem::path& path, const robot::RobotModel& model);

// The CSV layout of lib/retarget (frame, time_s, root xyz, root wxyz, joints, joint velocities).
void write_robot_csv(const std::filesystem::path& path, const retarget::RobotMotion& motion,
                     const robot::RobotModel& model);

}  // namespace sh::render
