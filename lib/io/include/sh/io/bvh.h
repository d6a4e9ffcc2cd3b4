// BVH (Biovision Hierarchy) motion files: the skeleton, the per-frame channel values, and the
// forward kinematics that turn them into joint positions.
//
// Reading. Tokens are separated by any whitespace (spaces, tabs, CR, LF, CRLF); keywords are
// matched without regard to case; a joint's name is the rest of its ROOT/JOINT line (names with
// spaces survive). Several ROOTs are accepted (each is a tree with parent -1; their channels
// follow one another in file order). The MOTION section holds one frame per line, as the format
// defines; a row with fewer or more values than the hierarchy's channels, a Frames count that
// differs from the rows present (a truncated file), Frame Time <= 0, or a value that is not a
// finite number is an sh::Error "<path>: line N: ...". Blank lines between rows are skipped.
// Nesting deeper than kBvhMaxDepth is rejected (the parser keeps its own stack).
//
// Conventions (the ones BVH and the common readers use):
//  * Rotation channels compose in file order as intrinsic rotations: "Zrotation Yrotation
//    Xrotation" is R = Rz * Ry * Rx, and a point p in the joint's frame is R * p + t in the
//    parent's. Angles are degrees.
//  * A position channel REPLACES the OFFSET component on its axis (root and non-root alike), as
//    Holden's BVH.py, MakeHuman and the exporters that write 6 channels on every joint
//    (MotionBuilder, Axis Neuron, Bandai-Namco) intend: their per-joint positions equal the
//    offsets at rest, so adding would double every bone. For the usual root (OFFSET 0 0 0) this
//    is the same as adding. Axes without a position channel keep the OFFSET value.
//  * End Sites are kept as joints named "<parent>_End" (made unique with a number if that name
//    is taken), end_site = true, no channels and an identity rotation: they give the tips of
//    fingers, toes and head to the kinematics.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::io {

constexpr int kBvhMaxDepth = 256;

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };
const char* bvh_channel_name(BvhChannel channel);  // "Xposition", ..., "Zrotation"

struct BvhJoint {
  std::string name;
  int parent = -1;  // index in BvhMotion::joints; -1 for a ROOT
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // OFFSET, file units
  std::vector<BvhChannel> channels;                  // file order; any order and subset
  int first_channel = 0;  // column of channels[0] in BvhMotion::values
  bool end_site = false;
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  // file order, so parents precede children; End Sites included
  double frame_time = 0;         // seconds
  motion::RowMatrixXd values;    // T x total channels, as in the file (degrees, file units)

  int num_frames() const { return static_cast<int>(values.rows()); }
  int num_joints() const { return static_cast<int>(joints.size()); }  // End Sites included
  int num_channels() const { return static_cast<int>(values.cols()); }
  double rate_hz() const { return frame_time > 0 ? 1.0 / frame_time : 0.0; }
  // Index of the joint whose name is `name`, or whose name after the last ':' is (so "Hips"
  // finds "mixamorig:Hips"); -1 if none.
  int find(const std::string& name) const;
};

// Parses BVH text; `where` names the source in errors.
BvhMotion parse_bvh(const std::string& text, const std::string& where);
BvhMotion read_bvh(const std::filesystem::path& path);

// The joint's rotation relative to its parent at a frame (identity without rotation channels).
// Frame or joint out of range: std::out_of_range.
Eigen::Matrix3d bvh_local_rotation(const BvhMotion& bvh, int frame, int joint);
// The joint's translation in its parent's frame, file units: OFFSET with position channels
// replacing their axes (see above).
Eigen::Vector3d bvh_local_translation(const BvhMotion& bvh, int frame, int joint);

// World (file frame) rotation and position of every joint, End Sites included; positions and
// translations are multiplied by `scale` (e.g. 0.01 for a file in cm).
struct BvhPose {
  std::vector<Eigen::Matrix3d> world_rotation;
  std::vector<Eigen::Vector3d> world_position;
};
void bvh_forward_kinematics(const BvhMotion& bvh, int frame, double scale, BvhPose* out);
// T x 3J: frame t, joint j at columns 3j..3j+2 (J = num_joints(), End Sites included).
motion::RowMatrixXd bvh_world_positions(const BvhMotion& bvh, double scale = 1.0);

}  // namespace sh::io
