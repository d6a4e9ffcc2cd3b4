// Resampling motion between frame rates: rotations by quaternion slerp, translations by lerp.
// Output frame k sits at time k / dst_fps; the last output frame is the last one at or before
// the input's last frame time, so no frame is extrapolated.
#pragma once

#include "sh/motion/types.h"

namespace sh::motion {

int resampled_length(int frames, double src_fps, double dst_fps);

// T x 3J axis-angle rows -> T' x 3J.
RowMatrixXd resample_axis_angle(const RowMatrixXd& aa, double src_fps, double dst_fps);
// T x 4J quaternion rows (w, x, y, z) -> T' x 4J unit quaternions. Each joint's track is made
// sign-continuous first (q and -q are one rotation), so the output is continuous rather than
// canonical (w >= 0). Throws std::invalid_argument on a zero quaternion.
RowMatrixXd resample_quat(const RowMatrixXd& q, double src_fps, double dst_fps);
// Any T x D rows, linearly.
RowMatrixXd resample_linear(const RowMatrixXd& x, double src_fps, double dst_fps);

}  // namespace sh::motion
