// The 333-d motion frame: 55 joints x 6D rotation (joint j at columns 6j..6j+5), then
// [dx, h, dz] (columns 330..332): the root's frame-to-frame displacement on the ground plane
// (per frame, not divided by dt) and its absolute height, in the Y-up SMPL-X/BEAT2 world.
//
// Encoding follows GestureLSM/EMAGE: x and z relative to frame 0, dx[t] = x[t] - x[t-1],
// dx[0] = dx[1]. Decoding integrates from frame 0 at `origin_xz` (default 0): x[0] = origin.x,
// x[t] = x[t-1] + dx[t]. So decode(encode(trans), trans[0].xz) == trans.
#pragma once

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::motion {

inline constexpr int kFrameDims = 333;
inline constexpr int kRotDims = 330;
inline constexpr int kTransCol = 330;  // first of the three [dx, h, dz] columns

// poses: T x 165 axis-angle, trans: T x 3 (metres). Returns T x 333.
RowMatrixXd encode_frames(const RowMatrixXd& poses, const RowMatrixXd& trans);
// The translation part alone: T x 3 -> T x 3 [dx, h, dz].
RowMatrixXd encode_root(const RowMatrixXd& trans);
RowMatrixXd decode_root(const RowMatrixXd& root, const Eigen::Vector2d& origin_xz = {0, 0});

struct DecodedFrames {
  RowMatrixXd poses;  // T x 165 axis-angle
  RowMatrixXd trans;  // T x 3
};
DecodedFrames decode_frames(const RowMatrixXd& frames, const Eigen::Vector2d& origin_xz = {0, 0});

}  // namespace sh::motion
