// BVH reading and forward kinematics: the real CMU and Mixamo files, synthetic files written
// here (every rotation order checked against Eigen products computed independently), every
// error the reader names, and truncated / byte-flipped copies that must read or fail cleanly.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "io_test_util.h"
#include "sh/io/bvh.h"

namespace sh::io {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Vector3d position(const motion::RowMatrixXd& p, int t, int j) {
  return Eigen::Vector3d(p(t, 3 * j), p(t, 3 * j + 1), p(t, 3 * j + 2));
}

int count_end_sites(const BvhMotion& bvh) {
  int n = 0;
  for (const BvhJoint& j : bvh.joints) n += j.end_site ? 1 : 0;
  return n;
}

// One ROOT with the given CHANNELS line and frame rows, and an End Site.
std::string single_joint_bvh(const std::string& channels, const std::vector<std::string>& rows,
                             const std::string& offset = "0 0 0") {
  std::string s = "HIERARCHY\nROOT Root\n{\n  OFFSET " + offset + "\n  CHANNELS " + channels +
                  "\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: " +
                  std::to_string(rows.size()) + "\nFrame Time: 0.01\n";
  for (const std::string& r : rows) s += r + "\n";
  return s;
}

// Root (6 channels) -> Child (3 rotations) -> End Site: a small file for the error tests.
const char* const kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "\t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 5 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "1 2 3 0 0 0 0 0 0\n"
    "1 2 3 90 0 0 0 0 0\n";

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// --- the real files -----------------------------------------------------------------------

TEST(BvhRead, CmuSubject01Take01) {
  SH_REQUIRE_SHARED(path, "mocap/cmu_01_01.bvh");
  const auto start = std::chrono::steady_clock::now();
  const BvhMotion bvh = read_bvh(path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 1.0) << "2 MB should parse well under a second";

  // 31 joints with channels (ROOT + 30 JOINT) and 7 End Sites (feet, head, 4 hand tips).
  const std::vector<std::string> names = {
      "Hips",        "LHipJoint",     "LeftUpLeg",      "LeftLeg",      "LeftFoot",     "LeftToeBase",
      "RHipJoint",   "RightUpLeg",    "RightLeg",       "RightFoot",    "RightToeBase", "LowerBack",
      "Spine",       "Spine1",        "Neck",           "Neck1",        "Head",         "LeftShoulder",
      "LeftArm",     "LeftForeArm",   "LeftHand",       "LeftFingerBase", "LFingers",   "LThumb",
      "RightShoulder", "RightArm",    "RightForeArm",   "RightHand",    "RightFingerBase", "RFingers",
      "RThumb"};
  EXPECT_EQ(bvh.num_joints(), 38);
  EXPECT_EQ(count_end_sites(bvh), 7);
  std::vector<std::string> real;
  for (const BvhJoint& j : bvh.joints) {
    if (!j.end_site) real.push_back(j.name);
  }
  EXPECT_EQ(real, names);
  EXPECT_EQ(bvh.joints[0].parent, -1);
  EXPECT_EQ(bvh.joints[static_cast<size_t>(bvh.find("LeftUpLeg"))].parent, bvh.find("LHipJoint"));
  EXPECT_EQ(bvh.joints[static_cast<size_t>(bvh.find("LeftToeBase") + 1)].name, "LeftToeBase_End");
  EXPECT_TRUE(bvh.joints[static_cast<size_t>(bvh.find("LeftToeBase_End"))].end_site);
  EXPECT_TRUE(bvh.joints[static_cast<size_t>(bvh.find("LeftToeBase_End"))].channels.empty());
  EXPECT_TRUE(bvh.joints[static_cast<size_t>(bvh.find("LeftUpLeg"))].offset.isApprox(
      Eigen::Vector3d(1.36306, -1.79463, 0.83929)));

  using C = BvhChannel;
  const std::vector<C> root = {C::kXposition, C::kYposition, C::kZposition,
                               C::kZrotation, C::kYrotation, C::kXrotation};
  const std::vector<C> zyx = {C::kZrotation, C::kYrotation, C::kXrotation};
  EXPECT_EQ(bvh.joints[0].channels, root);
  int column = 6;
  for (size_t j = 1; j < bvh.joints.size(); ++j) {
    if (bvh.joints[j].end_site) continue;
    EXPECT_EQ(bvh.joints[j].channels, zyx) << bvh.joints[j].name;
    EXPECT_EQ(bvh.joints[j].first_channel, column) << bvh.joints[j].name;
    column += 3;
  }

  EXPECT_EQ(bvh.num_frames(), 2752);
  EXPECT_EQ(bvh.num_channels(), 96);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.0083333);  // the file writes ".0083333"
  EXPECT_NEAR(bvh.rate_hz(), 120.0, 0.01);
  EXPECT_DOUBLE_EQ(bvh.values(0, 0), 9.3722);
  EXPECT_DOUBLE_EQ(bvh.values(0, 1), 17.8693);
  EXPECT_DOUBLE_EQ(bvh.values(0, 9), -17);
  EXPECT_DOUBLE_EQ(bvh.values(2751, 0), 8.8787);
  EXPECT_DOUBLE_EQ(bvh.values(2751, 95), -0.9244);

  // Geometry in frame 0: y is up; feet below the hips, head above, and every bone keeps its
  // OFFSET length through the whole take (the rotations are rotations).
  const motion::RowMatrixXd p = bvh_world_positions(bvh);
  ASSERT_EQ(p.rows(), 2752);
  ASSERT_EQ(p.cols(), 3 * 38);
  const int hips = bvh.find("Hips"), head = bvh.find("Head");
  EXPECT_TRUE(position(p, 0, hips).isApprox(Eigen::Vector3d(9.3722, 17.8693, -17.3198)));
  for (const char* foot : {"LeftFoot", "RightFoot", "LeftToeBase", "RightToeBase"}) {
    EXPECT_LT(position(p, 0, bvh.find(foot)).y(), position(p, 0, hips).y() - 10) << foot;
  }
  EXPECT_GT(position(p, 0, head).y(), position(p, 0, hips).y() + 5);
  for (int t = 0; t < bvh.num_frames(); t += 97) {
    for (int j = 1; j < bvh.num_joints(); ++j) {
      const int parent = bvh.joints[static_cast<size_t>(j)].parent;
      EXPECT_NEAR((position(p, t, j) - position(p, t, parent)).norm(),
                  bvh.joints[static_cast<size_t>(j)].offset.norm(), 1e-9);
    }
  }
  // CMU's BVH unit is the ASF's (1/0.45 inch = 0.05644 m): the subject is a plausible adult.
  const double unit_m = 0.0254 / 0.45;
  const motion::RowMatrixXd metres = bvh_world_positions(bvh, unit_m);
  EXPECT_TRUE(metres.isApprox(p * unit_m));
  const double stature = position(metres, 0, bvh.find("Head_End")).y() -
                         0.5 * (position(metres, 0, bvh.find("LeftToeBase")).y() +
                                position(metres, 0, bvh.find("RightToeBase")).y());
  EXPECT_GT(stature, 1.4);
  EXPECT_LT(stature, 2.0);
}

TEST(BvhRead, MixamoRigWithFingers) {
  SH_REQUIRE_SHARED(path, "mocap/mixamo_fingers.bvh");
  const BvhMotion bvh = read_bvh(path);
  // 55 joints with channels (ROOT + 54 JOINT: the "54 joints" the data notes count are the
  // JOINT blocks) and 15 End Sites.
  EXPECT_EQ(bvh.num_joints(), 70);
  EXPECT_EQ(count_end_sites(bvh), 15);
  EXPECT_EQ(bvh.num_channels(), 6 + 54 * 3);
  EXPECT_EQ(bvh.joints[0].name, "mixamorig:Hips");
  EXPECT_EQ(bvh.find("Hips"), 0);
  EXPECT_EQ(bvh.find("mixamorig:Hips"), 0);
  EXPECT_EQ(bvh.find("NoSuchJoint"), -1);
  EXPECT_EQ(bvh.num_frames(), 69);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.0333333);
  EXPECT_NEAR(bvh.rate_hz(), 30.0, 0.001);
  using C = BvhChannel;
  const std::vector<C> zyx = {C::kZrotation, C::kYrotation, C::kXrotation};
  for (size_t j = 1; j < bvh.joints.size(); ++j) {
    if (!bvh.joints[j].end_site) {
      EXPECT_EQ(bvh.joints[j].channels, zyx) << bvh.joints[j].name;
    }
  }
  // A joint named "...HeadTop_End" exists: its End Site must not collide with anything.
  EXPECT_GE(bvh.find("mixamorig:HeadTop_End"), 0);
  EXPECT_GE(bvh.find("mixamorig:HeadTop_End_End"), 0);

  const motion::RowMatrixXd p = bvh_world_positions(bvh);
  // The file is in centimetres: the hips stand about a metre high, the head end ~1.6-1.9 m.
  EXPECT_NEAR(position(p, 0, 0).y(), 98.2948, 1e-9);
  const double head_top = position(p, 0, bvh.find("HeadTop_End")).y();
  EXPECT_GT(head_top, 150);
  EXPECT_LT(head_top, 200);
  for (const std::string side : {"Left", "Right"}) {
    const int hand = bvh.find(side + "Hand");
    ASSERT_GE(hand, 0);
    int fingers = 0;
    for (const std::string finger : {"Thumb", "Index", "Middle", "Ring", "Pinky"}) {
      for (int k = 1; k <= 3; ++k) {
        const std::string name = side + "Hand" + finger + std::to_string(k);
        const int j = bvh.find(name);
        ASSERT_GE(j, 0) << name;
        ++fingers;
        // Each finger joint descends from this hand, and stays within a hand's reach of it.
        int a = j;
        while (a >= 0 && a != hand) a = bvh.joints[static_cast<size_t>(a)].parent;
        EXPECT_EQ(a, hand) << name;
        for (int t = 0; t < bvh.num_frames(); t += 17) {
          EXPECT_LT((position(p, t, j) - position(p, t, hand)).norm(), 25.0) << name << " frame " << t;
        }
      }
    }
    EXPECT_EQ(fingers, 15);
    // The hands are apart (not every joint collapsed on one point).
    EXPECT_GT((position(p, 0, bvh.find("LeftHand")) - position(p, 0, bvh.find("RightHand"))).norm(), 30);
  }
}

// --- synthetic files: rotation orders, positions, kinematics ------------------------------

TEST(BvhKinematics, EveryRotationOrderComposesIntrinsically) {
  const char* const axes = "XYZ";
  const double angles[3] = {30.0, -50.0, 75.0};
  int orders = 0;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      for (int c = 0; c < 3; ++c) {
        if (a == b || b == c || a == c) continue;
        ++orders;
        const std::string channels = std::string("3 ") + axes[a] + "rotation " + axes[b] + "rotation " +
                                     axes[c] + "rotation";
        SCOPED_TRACE(channels);
        const BvhMotion bvh = parse_bvh(single_joint_bvh(channels, {"30 -50 75"}), "order.bvh");
        const Eigen::Matrix3d expected =
            (Eigen::AngleAxisd(angles[0] * kDeg, Eigen::Vector3d::Unit(a)) *
             Eigen::AngleAxisd(angles[1] * kDeg, Eigen::Vector3d::Unit(b)) *
             Eigen::AngleAxisd(angles[2] * kDeg, Eigen::Vector3d::Unit(c)))
                .toRotationMatrix();
        EXPECT_TRUE(bvh_local_rotation(bvh, 0, 0).isApprox(expected, 1e-12));
        // The End Site has no channels: identity.
        EXPECT_TRUE(bvh_local_rotation(bvh, 0, 1).isIdentity());
        // And the tip (0,1,0) goes where the expected rotation takes it.
        BvhPose pose;
        bvh_forward_kinematics(bvh, 0, 1.0, &pose);
        EXPECT_TRUE(pose.world_position[1].isApprox(expected * Eigen::Vector3d(0, 1, 0), 1e-12));
      }
    }
  }
  EXPECT_EQ(orders, 6);
  EXPECT_STREQ(bvh_channel_name(BvhChannel::kZrotation), "Zrotation");
  EXPECT_STREQ(bvh_channel_name(BvhChannel::kXposition), "Xposition");
  // A single-axis channel and a two-axis subset.
  const BvhMotion one = parse_bvh(single_joint_bvh("1 Yrotation", {"90"}), "one.bvh");
  EXPECT_TRUE(bvh_local_rotation(one, 0, 0).isApprox(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix()));
  const BvhMotion two = parse_bvh(single_joint_bvh("2 Xrotation Zrotation", {"20 40"}), "two.bvh");
  EXPECT_TRUE(bvh_local_rotation(two, 0, 0).isApprox(
      (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(40 * kDeg, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix()));
}

TEST(BvhKinematics, RootPositionChannelsReplaceTheOffset) {
  const BvhMotion bvh = parse_bvh(
      single_joint_bvh("6 Xposition Yposition Zposition Zrotation Yrotation Xrotation",
                       {"10 20 30 0 0 0", "-1 -2 -3 0 0 90"}, "1 2 3"),
      "root.bvh");
  EXPECT_TRUE(bvh_local_translation(bvh, 0, 0).isApprox(Eigen::Vector3d(10, 20, 30)));
  EXPECT_TRUE(bvh_local_translation(bvh, 1, 0).isApprox(Eigen::Vector3d(-1, -2, -3)));
  EXPECT_TRUE(bvh_local_translation(bvh, 1, 1).isApprox(Eigen::Vector3d(0, 1, 0)));  // End Site: OFFSET
  // Only the axes with a channel are replaced; positions may come in any order, after rotations.
  const BvhMotion partial = parse_bvh(single_joint_bvh("3 Zrotation Yposition Xposition", {"0 7 8"}, "1 2 3"),
                                      "partial.bvh");
  EXPECT_TRUE(bvh_local_translation(partial, 0, 0).isApprox(Eigen::Vector3d(8, 7, 3)));
  // Scaled FK: the root at 10 * (-1, -2, -3); Xrotation 90 takes the tip (0,1,0) to (0,0,1).
  BvhPose pose;
  bvh_forward_kinematics(bvh, 1, 10.0, &pose);
  EXPECT_TRUE(pose.world_position[0].isApprox(Eigen::Vector3d(-10, -20, -30)));
  EXPECT_TRUE(pose.world_position[1].isApprox(Eigen::Vector3d(-10, -20, -20), 1e-12));
}

TEST(BvhKinematics, SixChannelChildAndTwoJointChain) {
  // Root rotated 90 degrees about z; Arm 2 units along x with its own 6 channels; End Site 1
  // further along x.
  const std::string text =
      "HIERARCHY\nROOT Root\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
      " JOINT Arm\n {\n  OFFSET 2 0 0\n  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n"
      "  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\n"
      "MOTION\nFrames: 3\nFrame Time: 0.5\n"
      "90 0 0   2 0 0   0 0 0\n"    // child's position channels = its OFFSET (rest)
      "90 0 0   3 0 0   0 0 90\n"   // bone stretched to 3, child turned 90 about z
      "0 0 0    0 4 0   90 0 0\n";  // child moved to (0,4,0), turned about x
  const BvhMotion bvh = parse_bvh(text, "chain.bvh");
  ASSERT_EQ(bvh.num_joints(), 3);
  EXPECT_EQ(bvh.joints[1].first_channel, 3);
  EXPECT_EQ(bvh.joints[2].name, "Arm_End");
  EXPECT_EQ(bvh.rate_hz(), 2.0);
  const motion::RowMatrixXd p = bvh_world_positions(bvh);
  // Frame 0: Rz(90) takes x to y: Arm at (0,2,0), tip at (0,3,0) (replace, not offset + channel).
  EXPECT_TRUE(position(p, 0, 1).isApprox(Eigen::Vector3d(0, 2, 0), 1e-12));
  EXPECT_TRUE(position(p, 0, 2).isApprox(Eigen::Vector3d(0, 3, 0), 1e-12));
  // Frame 1: Arm at Rz(90)(3,0,0) = (0,3,0); tip at Arm + Rz(180)(1,0,0) = (-1,3,0).
  EXPECT_TRUE(position(p, 1, 1).isApprox(Eigen::Vector3d(0, 3, 0), 1e-12));
  EXPECT_TRUE(position(p, 1, 2).isApprox(Eigen::Vector3d(-1, 3, 0), 1e-12));
  // Frame 2: tip on the x axis of an x-rotated frame stays at +x.
  EXPECT_TRUE(position(p, 2, 2).isApprox(Eigen::Vector3d(1, 4, 0), 1e-12));
  BvhPose pose;
  bvh_forward_kinematics(bvh, 1, 1.0, &pose);
  EXPECT_TRUE(pose.world_rotation[2].isApprox(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
  EXPECT_TRUE(bvh_local_translation(bvh, 1, 1).isApprox(Eigen::Vector3d(3, 0, 0)));
  EXPECT_THROW(bvh_local_rotation(bvh, 3, 0), std::out_of_range);
  EXPECT_THROW(bvh_local_translation(bvh, 0, 3), std::out_of_range);
}

TEST(BvhRead, ToleratesLayoutVariants) {
  // CRLF, tabs and runs of spaces, a BOM, lower-case keywords, "{" on the name line, names with
  // spaces, "Frames:2" and "Frame Time :", blank lines between rows, '+' signs, two ROOTs.
  const std::string text =
      "\xEF\xBB\xBFHIERARCHY\r\n"
      "ROOT   Left Hand {\r\n"
      "\t OFFSET\t1   2\t3\r\n"
      "  channels 3 zrotation Xrotation YROTATION   \r\n"
      "  End Site\r\n  {\r\n OFFSET 0 0 1\r\n }\r\n"
      "}\r\n"
      "ROOT Prop\r\n{\r\nOFFSET 0 0 0\r\nCHANNELS 1 Xposition\r\n}\r\n"
      "motion\r\n"
      "Frames:2\r\n"
      "Frame Time : 0.04\r\n"
      "\r\n"
      "+1.5\t 2  3   4\r\n"
      "\r\n"
      "-1e1 .5 0 -0\r\n"
      "\r\n";
  const BvhMotion bvh = parse_bvh(text, "variants.bvh");
  ASSERT_EQ(bvh.num_joints(), 3);
  EXPECT_EQ(bvh.joints[0].name, "Left Hand");
  EXPECT_EQ(bvh.joints[1].name, "Left Hand_End");
  EXPECT_EQ(bvh.joints[2].name, "Prop");
  EXPECT_EQ(bvh.joints[2].parent, -1);
  EXPECT_EQ(bvh.joints[2].first_channel, 3);
  EXPECT_TRUE(bvh.joints[0].offset.isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_EQ(bvh.num_frames(), 2);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.04);
  motion::RowMatrixXd expected(2, 4);
  expected << 1.5, 2, 3, 4, -10, 0.5, 0, 0;
  EXPECT_EQ(bvh.values, expected);
  EXPECT_TRUE(bvh_local_translation(bvh, 0, 2).isApprox(Eigen::Vector3d(4, 0, 0)));

  // Old Mac line ends (lone CR) count as lines too: the error names line 4.
  EXPECT_SH_ERROR(parse_bvh("HIERARCHY\rROOT A\r{ OFFSET 0 0 0\rCHANNELS 1 Qrotation\r}\r", "cr.bvh"),
                  "cr.bvh", "line 4", "Qrotation");

  // Frames: 0 is an empty take.
  const BvhMotion empty = parse_bvh(single_joint_bvh("1 Xrotation", {}), "empty.bvh");
  EXPECT_EQ(empty.num_frames(), 0);
  EXPECT_EQ(empty.num_channels(), 1);
  EXPECT_EQ(bvh_world_positions(empty).rows(), 0);

  // End Site names stay unique when "<parent>_End" is taken or a joint has two End Sites.
  const std::string clash =
      "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n"
      "End Site\n{\nOFFSET 1 0 0\n}\nEnd Site\n{\nOFFSET 2 0 0\n}\n"
      "JOINT A_End\n{\nOFFSET 0 1 0\nCHANNELS 1 Yrotation\n}\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 1\n0 0\n";
  const BvhMotion c = parse_bvh(clash, "clash.bvh");
  ASSERT_EQ(c.num_joints(), 4);
  EXPECT_EQ(c.joints[1].name, "A_End2");
  EXPECT_EQ(c.joints[2].name, "A_End3");
  EXPECT_EQ(c.joints[3].name, "A_End");
}

// --- errors -------------------------------------------------------------------------------

TEST(BvhErrors, NameTheFileTheLineAndTheProblem) {
  const std::string small = kSmall;
  ASSERT_NO_THROW(parse_bvh(small, "small.bvh"));
  const BvhMotion ok = parse_bvh(small, "small.bvh");
  EXPECT_EQ(ok.num_joints(), 3);

  EXPECT_SH_ERROR(parse_bvh("", "e.bvh"), "e.bvh", "line 1", "empty file");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "HIERARCHY", "HIERARCHX"), "e.bvh"), "e.bvh", "line 1",
                  "expected HIERARCHY");
  EXPECT_SH_ERROR(parse_bvh("HIERARCHY\n", "e.bvh"), "e.bvh", "no ROOT");
  EXPECT_SH_ERROR(parse_bvh("HIERARCHY\nMOTION\n", "e.bvh"), "e.bvh", "line 2", "MOTION before any ROOT");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "ROOT Hips", "ROOT"), "e.bvh"), "line 2", "ROOT without a name");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "ROOT Hips\n{", "ROOT Hips\n("), "e.bvh"), "line 3",
                  "expected '{'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\t}\n}\n", "\t}\n"), "e.bvh"), "e.bvh", "line 15",
                  "unbalanced braces", "'Hips'", "line 2");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\t}\n}\n", "\t}\n}\n}\n"), "e.bvh"), "e.bvh", "line 16",
                  "unbalanced braces");
  EXPECT_SH_ERROR(parse_bvh(small.substr(0, small.find("MOTION")), "e.bvh"), "no MOTION");
  EXPECT_SH_ERROR(parse_bvh(small.substr(0, small.find("\t}\n}")), "e.bvh"), "unbalanced braces", "not closed");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Xrotation Yrotation\n\t\t", "Xrotation Wrotation\n\t\t"), "e.bvh"),
                  "line 9", "unknown channel 'Wrotation'", "'Chest'");
  // Tokens in messages stay printable: valid UTF-8 is kept, control bytes and broken UTF-8 are '?'.
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Xrotation Yrotation\n\t\t", "Xr\xC3\xB6tation Yrotation\n\t\t"),
                            "e.bvh"),
                  "unknown channel 'Xr\xC3\xB6tation'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Xrotation Yrotation\n\t\t", "X\x01\xFFrotation Yrotation\n\t\t"),
                            "e.bvh"),
                  "unknown channel 'X??rotation'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "CHANNELS 3", "CHANNELS 0"), "e.bvh"), "line 9", "not 1..6");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "CHANNELS 6", "CHANNELS 7"), "e.bvh"), "line 5", "not 1..6");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "CHANNELS 3", "CHANNELS 2"), "e.bvh"), "line 9",
                  "CHANNELS 2", "names 3");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "CHANNELS 3", "CHANNELS x"), "e.bvh"), "line 9", "no count");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Zrotation Xrotation Yrotation\n\t\t",
                                         "Zrotation Xrotation Zrotation\n\t\t"), "e.bvh"),
                  "line 9", "repeated");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "OFFSET 0 10 0", "OFFSET 0 1O 0"), "e.bvh"), "line 8",
                  "OFFSET value '1O'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "OFFSET 0 10 0", "OFFSET 0 nan 0"), "e.bvh"), "line 8",
                  "not a finite");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\t\tOFFSET 0 10 0\n", ""), "e.bvh"), "'Chest'", "no OFFSET");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n", ""), "e.bvh"),
                  "'Chest'", "no CHANNELS");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "OFFSET 0 5 0", "OFFSET 0 5 0 CHANNELS 1 Xrotation"), "e.bvh"),
                  "line 12", "End Site of 'Chest' has CHANNELS");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "OFFSET 0 5 0", "OFFSET 0 5 0 JOINT X {"), "e.bvh"), "line 12",
                  "End Site", "child");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "JOINT Chest", "JOINT Hips"), "e.bvh"), "line 6",
                  "duplicate joint name 'Hips'", "line 2");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "End Site", "End Sight"), "e.bvh"), "line 10", "End Site");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\tJOINT Chest", "\tBONE Chest"), "e.bvh"), "line 6",
                  "unexpected 'BONE'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\tJOINT Chest", "\tROOT Chest"), "e.bvh"), "line 6", "ROOT inside");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "\t}\n}\n", "\t}\n"), "e.bvh"), "not closed");

  // MOTION header.
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frame: 2"), "e.bvh"), "line 17", "Frames:");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames: -2"), "e.bvh"), "line 17", "frame count");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames: two"), "e.bvh"), "line 17", "'two'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames:"), "e.bvh"), "line 17", "has no value");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Time: 0"), "e.bvh"), "line 18",
                  "Frame Time '0' is not a positive number");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Time: -0.01"), "e.bvh"), "line 18",
                  "not a positive");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Time: nan"), "e.bvh"), "line 18",
                  "not a positive");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Time:"), "e.bvh"), "line 18",
                  "no value");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Rate: 30"), "e.bvh"), "line 18",
                  "Frame Time:");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frame Time: 0.0333333", "Frame Time: 0.03 x"), "e.bvh"),
                  "line 18", "after Frame Time");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames: 99999999999"), "e.bvh"), "line 17",
                  "after 2 of 99999999999 frames", "truncated");

  // Rows.
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90 0 0 0 0 0", "1 2 3 90 0 0 0 0"), "e.bvh"), "line 20",
                  "frame 1 has 8 values, expected 9");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90 0 0 0 0 0", "1 2 3 90 0 0 0 0 0 0"), "e.bvh"),
                  "line 20", "frame 1 has more than 9 values");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90", "1 2 3 9O"), "e.bvh"), "line 20", "'9O'",
                  "not a finite number");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90", "1 2 3 nan"), "e.bvh"), "line 20", "'nan'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90", "1 2 3 inf"), "e.bvh"), "line 20", "'inf'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90", "1 2 3 1e999"), "e.bvh"), "line 20", "'1e999'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90", "1 2 3 +-9"), "e.bvh"), "line 20", "'+-9'");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames: 3"), "e.bvh"), "after 2 of 3 frames",
                  "line 17", "truncated");
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "Frames: 2", "Frames: 1"), "e.bvh"), "line 20",
                  "more frame rows than Frames: 1");
  // A row split over two lines is two short rows (BVH is one frame per line).
  EXPECT_SH_ERROR(parse_bvh(replace_once(small, "1 2 3 90 0", "1 2 3 90\n0"), "e.bvh"), "line 20",
                  "frame 1 has 4 values");

  // Depth: a 300-deep chain is refused, not recursed into; 200 deep reads.
  for (const int depth : {200, 300}) {
    std::string deep = "HIERARCHY\n";
    for (int d = 0; d < depth; ++d) {
      deep += (d == 0 ? "ROOT J" : "JOINT J") + std::to_string(d) + "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n";
    }
    for (int d = 0; d < depth; ++d) deep += "}\n";
    deep += "MOTION\nFrames: 1\nFrame Time: 0.1\n";
    for (int d = 0; d < depth; ++d) deep += "1 ";
    deep += "\n";
    if (depth <= kBvhMaxDepth) {
      const BvhMotion bvh = parse_bvh(deep, "deep.bvh");
      EXPECT_EQ(bvh.num_joints(), depth);
      // Tip at the end of `depth` unit bones, each turned 1 degree: an arc of radius ~57.
      const motion::RowMatrixXd p = bvh_world_positions(bvh);
      EXPECT_GT(position(p, 0, depth - 1).norm(), 40.0);
    } else {
      EXPECT_SH_ERROR(parse_bvh(deep, "deep.bvh"), "deep.bvh", "line 1026", "deeper than 256");
    }
  }

  // A missing file names itself.
  const auto dir = sh::testing::temp_dir("bvh_errors");
  EXPECT_SH_ERROR(read_bvh(dir / "absent.bvh"), "absent.bvh");
  test::write_bytes(dir / "short.bvh", small.substr(0, small.size() - 6));
  EXPECT_SH_ERROR(read_bvh(dir / "short.bvh"), (dir / "short.bvh").string(), "line 20", "frame 1 has 6 values");
}

// --- corrupted copies ---------------------------------------------------------------------

// Truncations at ~30 offsets and 200 byte changes (half inside the HIERARCHY, where the parser
// branches, half anywhere): each reads or throws sh::Error naming the file; a read result has
// consistent shapes and FK runs on it.
void expect_reads_or_fails_cleanly(const std::string& original, const std::string& where) {
  std::mt19937 rng(20240611);
  const size_t motion_at = original.find("MOTION");
  const size_t header_end =
      motion_at == std::string::npos ? original.size() : std::min(original.size(), motion_at + 40);
  int read = 0, failed = 0;
  auto attempt = [&](const std::string& bytes, const std::string& what) {
    SCOPED_TRACE(what);
    try {
      const BvhMotion bvh = parse_bvh(bytes, where);
      ++read;
      ASSERT_GT(bvh.num_joints(), 0);
      int channels = 0;
      for (const BvhJoint& j : bvh.joints) {
        ASSERT_EQ(j.first_channel, channels);
        channels += static_cast<int>(j.channels.size());
        ASSERT_LT(j.parent, static_cast<int>(&j - bvh.joints.data()));
      }
      ASSERT_EQ(bvh.num_channels(), channels);
      ASSERT_GT(bvh.frame_time, 0);
      if (bvh.num_frames() > 0) {
        BvhPose pose;
        bvh_forward_kinematics(bvh, bvh.num_frames() - 1, 1.0, &pose);
        ASSERT_EQ(pose.world_position.size(), bvh.joints.size());
      }
    } catch (const sh::Error& e) {
      ++failed;
      EXPECT_EQ(e.path(), where);
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
      EXPECT_NE(e.problem().find("line "), std::string::npos) << e.what();
    }
  };
  for (int k = 1; k <= 30; ++k) {
    // Spread over the whole file, plus cuts inside the header where most keywords are.
    const size_t cut = k <= 15 ? original.size() * static_cast<size_t>(k) / 16
                               : header_end * static_cast<size_t>(k - 15) / 16;
    attempt(original.substr(0, cut), "truncated at " + std::to_string(cut));
  }
  for (int k = 0; k < 200; ++k) {
    std::string bytes = original;
    const size_t limit = (k % 2 == 0) ? header_end : bytes.size();
    const size_t at = std::uniform_int_distribution<size_t>(0, limit - 1)(rng);
    bytes[at] = static_cast<char>(bytes[at] ^ static_cast<char>(std::uniform_int_distribution<int>(1, 255)(rng)));
    attempt(bytes, "byte " + std::to_string(at) + " changed");
  }
  EXPECT_EQ(read + failed, 230);
  EXPECT_GE(failed, 28);  // every cut fails unless it falls inside the very last value
}

TEST(BvhCorruption, SmallSyntheticFile) { expect_reads_or_fails_cleanly(kSmall, "/tmp/small.bvh"); }

TEST(BvhCorruption, CmuFile) {
  SH_REQUIRE_SHARED(path, "mocap/cmu_01_01.bvh");
  expect_reads_or_fails_cleanly(test::read_bytes(path), path.string());
}

TEST(BvhCorruption, MixamoFile) {
  SH_REQUIRE_SHARED(path, "mocap/mixamo_fingers.bvh");
  expect_reads_or_fails_cleanly(test::read_bytes(path), path.string());
}

}  // namespace
}  // namespace sh::io
