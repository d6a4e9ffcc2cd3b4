// Public skeleton formats into SMPL-X: BVH captures (CMU, LAFAN1, Mixamo rigs) fitted as
// virtual markers at their joints, glove BVH finger rotations as SMPL-X hand poses, and AMASS
// SMPL-X / SMPL+H npz files turned into the toolkit's Y-up frame.
//
// A BVH skeleton differs from SMPL-X in rest pose and in where its joints sit, so its rotations
// are not copied: each mapped BVH joint becomes a marker riding the SMPL-X joint it names, and
// the ordinary two-stage fit (fit.h) finds the pose; stage one absorbs the joint-placement
// differences into the markers' offsets. This is the same route GMR's users take through IK.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "sh/io/bvh.h"
#include "sh/io/markers.h"
#include "sh/mocap/layout.h"
#include "sh/motion/clip.h"

namespace sh::mocap {

// BVH joint name -> SMPL-X joint name, for the body joints.
using JointMap = std::vector<std::pair<std::string, std::string>>;
// "cmu" (CMU's BVH conversions), "lafan1" and "mixamo" (also finds "mixamorig:" names).
JointMap builtin_joint_map(const std::string& name);
// The map whose BVH names the file has most of (at least 8), or std::invalid_argument.
JointMap detect_joint_map(const io::BvhMotion& bvh);

// The mapped joints' world positions as markers named by their SMPL-X joints, in metres
// (scale = metres per file unit; <= 0: from the leg length against `body`), Y up.
io::MarkerTrajectories bvh_joint_markers(const io::BvhMotion& bvh, const JointMap& map, double scale,
                                         const body::BodyModel& body);
// The matching layout: one marker at each mapped SMPL-X joint, no offset.
MarkerLayout joint_marker_layout(const JointMap& map);

// Finger rotations of a glove BVH (Noitom/Mixamo naming: <Side>Hand<Finger><1-3>) as SMPL-X hand
// poses, T x 90 (left 45, right 45, SMPL-X's finger order): each joint's local rotation relative
// to the calibration frame's (a flat hand = SMPL-X's zero pose). Unmapped joints stay 0.
motion::RowMatrixXd glove_hand_poses(const io::BvhMotion& bvh, int calibration_frame = 0);

// An AMASS npz (SMPL-X "stageii" poses T x 165, or SMPL+H T x 156 with jaw and eyes added as 0):
// Z-up turned to Y-up about the body's pelvis, resampled to 30 fps. sh::Error names the file.
motion::Clip read_amass_npz(const std::filesystem::path& path, const body::BodyModel& body);

}  // namespace sh::mocap
