// BVH kinematics: channel values to local and world transforms (the parser is bvh_parse.cpp).
#include "sh/io/bvh.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace sh::io {

namespace {

void check_indices(const BvhMotion& bvh, int frame, int joint, const char* what) {
  if (joint < 0 || joint >= bvh.num_joints()) {
    throw std::out_of_range(std::string(what) + ": joint " + std::to_string(joint) + " of " +
                            std::to_string(bvh.num_joints()));
  }
  const BvhJoint& j = bvh.joints[static_cast<size_t>(joint)];
  if (j.parent >= joint || j.first_channel < 0 ||
      j.first_channel + static_cast<long>(j.channels.size()) > bvh.values.cols()) {
    throw std::out_of_range(std::string(what) + ": joint " + std::to_string(joint) +
                            " has a parent after it or channels outside the values");
  }
  if (frame < 0 || frame >= bvh.num_frames()) {
    throw std::out_of_range(std::string(what) + ": frame " + std::to_string(frame) + " of " +
                            std::to_string(bvh.num_frames()));
  }
}

constexpr double kDegrees = 3.14159265358979323846 / 180.0;

// Axis index 0..2 for a position channel, 3..5 for a rotation channel.
int channel_code(BvhChannel c) { return static_cast<int>(c); }

}  // namespace

const char* bvh_channel_name(BvhChannel channel) {
  switch (channel) {
    case BvhChannel::kXposition: return "Xposition";
    case BvhChannel::kYposition: return "Yposition";
    case BvhChannel::kZposition: return "Zposition";
    case BvhChannel::kXrotation: return "Xrotation";
    case BvhChannel::kYrotation: return "Yrotation";
    case BvhChannel::kZrotation: return "Zrotation";
  }
  return "?";
}

int BvhMotion::find(const std::string& name) const {
  for (int j = 0; j < num_joints(); ++j) {
    const std::string& n = joints[static_cast<size_t>(j)].name;
    if (n == name) return j;
  }
  for (int j = 0; j < num_joints(); ++j) {
    const std::string& n = joints[static_cast<size_t>(j)].name;
    const auto colon = n.rfind(':');
    if (colon != std::string::npos && n.compare(colon + 1, std::string::npos, name) == 0) return j;
  }
  return -1;
}

Eigen::Matrix3d bvh_local_rotation(const BvhMotion& bvh, int frame, int joint) {
  check_indices(bvh, frame, joint, "bvh_local_rotation");
  const BvhJoint& j = bvh.joints[static_cast<size_t>(joint)];
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k < j.channels.size(); ++k) {
    const int code = channel_code(j.channels[k]);
    if (code < 3) continue;
    const double radians = bvh.values(frame, j.first_channel + static_cast<int>(k)) * kDegrees;
    // Right-multiplying applies each later channel about the already rotated axes: the
    // intrinsic composition BVH defines.
    r = r * Eigen::AngleAxisd(radians, Eigen::Vector3d::Unit(code - 3)).toRotationMatrix();
  }
  return r;
}

Eigen::Vector3d bvh_local_translation(const BvhMotion& bvh, int frame, int joint) {
  check_indices(bvh, frame, joint, "bvh_local_translation");
  const BvhJoint& j = bvh.joints[static_cast<size_t>(joint)];
  Eigen::Vector3d t = j.offset;
  for (size_t k = 0; k < j.channels.size(); ++k) {
    const int code = channel_code(j.channels[k]);
    if (code < 3) t(code) = bvh.values(frame, j.first_channel + static_cast<int>(k));
  }
  return t;
}

void bvh_forward_kinematics(const BvhMotion& bvh, int frame, double scale, BvhPose* out) {
  const size_t n = bvh.joints.size();
  out->world_rotation.resize(n);
  out->world_position.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const int joint = static_cast<int>(j);
    const Eigen::Matrix3d local_r = bvh_local_rotation(bvh, frame, joint);
    const Eigen::Vector3d local_t = bvh_local_translation(bvh, frame, joint) * scale;
    const int parent = bvh.joints[j].parent;
    if (parent < 0) {
      out->world_rotation[j] = local_r;
      out->world_position[j] = local_t;
    } else {
      // Parents precede children (parse order), so the parent's world transform is ready.
      const auto p = static_cast<size_t>(parent);
      out->world_rotation[j] = out->world_rotation[p] * local_r;
      out->world_position[j] = out->world_position[p] + out->world_rotation[p] * local_t;
    }
  }
}

motion::RowMatrixXd bvh_world_positions(const BvhMotion& bvh, double scale) {
  motion::RowMatrixXd out(bvh.num_frames(), 3 * bvh.num_joints());
  BvhPose pose;
  for (int t = 0; t < bvh.num_frames(); ++t) {
    bvh_forward_kinematics(bvh, t, scale, &pose);
    for (int j = 0; j < bvh.num_joints(); ++j) {
      out.block<1, 3>(t, 3 * j) = pose.world_position[static_cast<size_t>(j)].transpose();
    }
  }
  return out;
}

}  // namespace sh::io
