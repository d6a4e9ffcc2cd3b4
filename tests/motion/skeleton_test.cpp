#include "sh/motion/skeleton.h"

#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace sh::motion {
namespace {

TEST(MotionSkeleton, CountsAndUniqueNames) {
  EXPECT_EQ(kNumJoints, 55);
  EXPECT_EQ(kPoseDims, 165);
  std::set<std::string_view> names(kJointNames.begin(), kJointNames.end());
  EXPECT_EQ(names.size(), 55u);
  for (std::string_view n : kJointNames) EXPECT_FALSE(n.empty());
}

TEST(MotionSkeleton, ParentsPrecedeChildren) {
  EXPECT_EQ(kParents[0], -1);
  for (int j = 1; j < kNumJoints; ++j) {
    EXPECT_GE(kParents[j], 0) << "joint " << j;
    EXPECT_LT(kParents[j], j) << "joint " << j << " " << kJointNames[j];
  }
}

TEST(MotionSkeleton, KnownNamesAndParents) {
  EXPECT_EQ(kJointNames[0], "pelvis");
  EXPECT_EQ(kJointNames[3], "spine1");
  EXPECT_EQ(kJointNames[15], "head");
  EXPECT_EQ(kJointNames[21], "right_wrist");
  EXPECT_EQ(kJointNames[22], "jaw");
  EXPECT_EQ(kJointNames[23], "left_eye_smplhf");
  EXPECT_EQ(kJointNames[24], "right_eye_smplhf");
  EXPECT_EQ(kJointNames[25], "left_index1");
  EXPECT_EQ(kJointNames[31], "left_pinky1");  // pinky before ring in SMPL-X order
  EXPECT_EQ(kJointNames[34], "left_ring1");
  EXPECT_EQ(kJointNames[39], "left_thumb3");
  EXPECT_EQ(kJointNames[40], "right_index1");
  EXPECT_EQ(kJointNames[54], "right_thumb3");
  EXPECT_EQ(kParents[joint_index("jaw")], joint_index("head"));
  EXPECT_EQ(kParents[joint_index("left_eye_smplhf")], joint_index("head"));
  EXPECT_EQ(kParents[joint_index("head")], joint_index("neck"));
  EXPECT_EQ(kParents[joint_index("left_shoulder")], joint_index("left_collar"));
  EXPECT_EQ(kParents[joint_index("left_collar")], joint_index("spine3"));
  EXPECT_EQ(kParents[joint_index("left_index1")], joint_index("left_wrist"));
  EXPECT_EQ(kParents[joint_index("right_thumb1")], joint_index("right_wrist"));
  EXPECT_EQ(kParents[joint_index("right_thumb3")], joint_index("right_thumb2"));
  EXPECT_EQ(kParents[joint_index("left_foot")], joint_index("left_ankle"));
}

TEST(MotionSkeleton, TreeShape) {
  int children[kNumJoints] = {};
  for (int j = 1; j < kNumJoints; ++j) ++children[kParents[j]];
  EXPECT_EQ(children[joint_index("pelvis")], 3);
  EXPECT_EQ(children[joint_index("spine3")], 3);  // neck and both collars
  EXPECT_EQ(children[joint_index("head")], 3);    // jaw and both eyes
  EXPECT_EQ(children[joint_index("left_wrist")], 5);
  EXPECT_EQ(children[joint_index("right_wrist")], 5);
  int leaves = 0;
  for (int j = 0; j < kNumJoints; ++j) leaves += children[j] == 0;
  EXPECT_EQ(leaves, 15);  // jaw, 2 eyes, 2 feet, 10 finger tips
}

TEST(MotionSkeleton, LeftRightMirror) {
  // Each left_ joint has a right_ twin whose parent is the twin of the left parent.
  auto mirror = [](std::string_view n) -> std::string {
    std::string s(n);
    if (s.rfind("left_", 0) == 0) return "right_" + s.substr(5);
    if (s.rfind("right_", 0) == 0) return "left_" + s.substr(6);
    return s;
  };
  int pairs = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const int m = joint_index(mirror(kJointNames[j]));
    ASSERT_GE(m, 0) << kJointNames[j];
    if (m != j) ++pairs;
    if (kParents[j] < 0) continue;
    EXPECT_EQ(kParents[m], joint_index(mirror(kJointNames[kParents[j]]))) << kJointNames[j];
  }
  EXPECT_EQ(pairs, 2 * 24);  // hip..wrist and collar (8) + eye + 15 fingers per side
}

TEST(MotionSkeleton, JointIndex) {
  for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(joint_index(kJointNames[j]), j);
  EXPECT_EQ(joint_index("left_eye"), -1);
  EXPECT_EQ(joint_index(""), -1);
  EXPECT_EQ(joint_index("Pelvis"), -1);
}

TEST(MotionSkeleton, PoseSlicesCoverThePose) {
  int next = 0;
  for (const PoseSlice& s : kPoseSlices) {
    EXPECT_EQ(s.begin, next) << s.name;
    EXPECT_EQ(s.size % 3, 0) << s.name;
    next = s.begin + s.size;
  }
  EXPECT_EQ(next, kPoseDims);
  EXPECT_EQ(pose_slice("global_orient").begin, 0);
  EXPECT_EQ(pose_slice("body_pose").size, 63);
  EXPECT_EQ(pose_slice("jaw_pose").begin, 3 * joint_index("jaw"));
  EXPECT_EQ(pose_slice("leye_pose").begin, 3 * joint_index("left_eye_smplhf"));
  EXPECT_EQ(pose_slice("reye_pose").begin, 3 * joint_index("right_eye_smplhf"));
  EXPECT_EQ(pose_slice("left_hand_pose").begin, 3 * joint_index("left_index1"));
  EXPECT_EQ(pose_slice("right_hand_pose").begin, 3 * joint_index("right_index1"));
  EXPECT_EQ(pose_slice("right_hand_pose").size, 45);
  EXPECT_THROW(pose_slice("hand_pose"), std::invalid_argument);
}

}  // namespace
}  // namespace sh::motion
