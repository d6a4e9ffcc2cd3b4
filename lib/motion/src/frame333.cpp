// The packed 333-d frame (generator-and-benchmark.md 1.2-1.3): 55 x 6D rotations, then the
// root as [dx, h, dz]. Shapes are checked here because every model and metric downstream
// slices these columns by fixed offsets; a wrong width would silently mix joints.
#include "sh/motion/frame333.h"

#include <stdexcept>
#include <string>

#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"

namespace sh::motion {
namespace {

std::string shape(const RowMatrixXd& m) {
  return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
}

void require_cols(const RowMatrixXd& m, int cols, const char* fn, const char* what) {
  if (m.cols() != cols) {
    throw std::invalid_argument(std::string(fn) + ": " + what + " must be T x " +
                                std::to_string(cols) + ", got " + shape(m));
  }
}

}  // namespace

RowMatrixXd encode_root(const RowMatrixXd& trans) {
  require_cols(trans, 3, "encode_root", "trans");
  const Eigen::Index T = trans.rows();
  RowMatrixXd root(T, 3);
  if (T == 0) return root;
  // Differences of x and z; subtracting frame 0 first (as GestureLSM does) cancels in the
  // difference, so the deltas are taken from the absolute values directly.
  for (Eigen::Index t = 1; t < T; ++t) {
    root(t, 0) = trans(t, 0) - trans(t - 1, 0);
    root(t, 2) = trans(t, 2) - trans(t - 1, 2);
  }
  // Frame 0 has no predecessor: it repeats frame 1's delta (zero for a single frame).
  root(0, 0) = T > 1 ? root(1, 0) : 0.0;
  root(0, 2) = T > 1 ? root(1, 2) : 0.0;
  root.col(1) = trans.col(1);  // absolute height, not a velocity
  return root;
}

RowMatrixXd decode_root(const RowMatrixXd& root, const Eigen::Vector2d& origin_xz) {
  require_cols(root, 3, "decode_root", "root");
  const Eigen::Index T = root.rows();
  RowMatrixXd trans(T, 3);
  if (T == 0) return trans;
  trans(0, 0) = origin_xz.x();
  trans(0, 2) = origin_xz.y();
  // dx[0] is a copy of dx[1], not a step: integration starts at frame 1.
  for (Eigen::Index t = 1; t < T; ++t) {
    trans(t, 0) = trans(t - 1, 0) + root(t, 0);
    trans(t, 2) = trans(t - 1, 2) + root(t, 2);
  }
  trans.col(1) = root.col(1);
  return trans;
}

RowMatrixXd encode_frames(const RowMatrixXd& poses, const RowMatrixXd& trans) {
  require_cols(poses, kPoseDims, "encode_frames", "poses (axis-angle)");
  require_cols(trans, 3, "encode_frames", "trans");
  if (poses.rows() != trans.rows()) {
    throw std::invalid_argument("encode_frames: poses has " + std::to_string(poses.rows()) +
                                " frames but trans has " + std::to_string(trans.rows()));
  }
  // Written in place rather than through axis_angle_to_6d: for a long clip the temporary
  // and its copy cost more (page faults on fresh memory) than the rotations themselves.
  RowMatrixXd frames(poses.rows(), kFrameDims);
  for (Eigen::Index t = 0; t < poses.rows(); ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::Vector3d aa = poses.block<1, 3>(t, 3 * j).transpose();
      frames.block<1, 6>(t, 6 * j) = matrix_to_6d(axis_angle_to_matrix(aa)).transpose();
    }
  }
  frames.rightCols(3) = encode_root(trans);
  return frames;
}

DecodedFrames decode_frames(const RowMatrixXd& frames, const Eigen::Vector2d& origin_xz) {
  require_cols(frames, kFrameDims, "decode_frames", "frames");
  DecodedFrames out;
  out.poses.resize(frames.rows(), kPoseDims);
  for (Eigen::Index t = 0; t < frames.rows(); ++t) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Vector6d d = frames.block<1, 6>(t, 6 * j).transpose();
      out.poses.block<1, 3>(t, 3 * j) = matrix_to_axis_angle(sixd_to_matrix(d)).transpose();
    }
  }
  out.trans = decode_root(frames.rightCols(3), origin_xz);
  return out;
}

}  // namespace sh::motion
