// The SMPL-X 55-joint tree: names, parents, and the slices of the 165-d axis-angle pose.
//
// Order = SMPL-X pose order (pelvis first; fingers per hand in the order index, middle,
// pinky, ring, thumb). Parents precede children, so one forward pass over the joints is FK.
#pragma once

#include <array>
#include <string_view>

namespace sh::motion {

inline constexpr int kNumJoints = 55;
inline constexpr int kPoseDims = 3 * kNumJoints;  // 165

extern const std::array<std::string_view, kNumJoints> kJointNames;
extern const std::array<int, kNumJoints> kParents;  // -1 for the pelvis

// -1 if the name is not an SMPL-X joint.
int joint_index(std::string_view name);

// A named range of the 165-d pose vector: columns [begin, begin + size).
struct PoseSlice {
  std::string_view name;
  int begin;
  int size;
};
// global_orient 0:3, body_pose 3:66, jaw 66:69, leye_pose 69:72, reye_pose 72:75,
// left_hand_pose 75:120, right_hand_pose 120:165 (the SMPL-X layer's argument names).
extern const std::array<PoseSlice, 7> kPoseSlices;
const PoseSlice& pose_slice(std::string_view name);  // throws std::invalid_argument if unknown

}  // namespace sh::motion
