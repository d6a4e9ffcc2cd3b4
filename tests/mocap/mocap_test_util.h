// Known-truth captures for the mocap tests: markers synthesised from a real BEAT2 clip through
// the stand-in body and a built-in layout, and the joint error of a fit against that truth.
#pragma once

#include <fstream>
#include <string>

#include "sh/body/forward.h"
#include "sh/datasets/beat2.h"
#include "sh/io/markers.h"
#include "sh/mocap/fit.h"
#include "sh/mocap/layout.h"
#include "sh/motion/resample.h"
#include "sh/testing/testing.h"

namespace sh::mocap::test {

struct KnownTruth {
  motion::RowMatrixXd poses, trans;  // at the capture rate
  Eigen::VectorXd betas;
  io::MarkerTrajectories markers;    // noise-free, body frame (Y up)
  std::vector<int> segment;          // per marker: the joint it rides on
};

// Frames [first, first + count) of the clip, resampled to `rate_hz`, hands flat; markers of
// `layout` placed by the stand-in with the clip's first two betas.
inline KnownTruth make_truth(const std::filesystem::path& clip_path, int first, int count, double rate_hz,
                             const std::string& layout) {
  const motion::Clip clip = datasets::read_beat2_npz(clip_path);
  KnownTruth k;
  motion::RowMatrixXd poses = clip.poses.middleRows(first, count);
  motion::RowMatrixXd trans = clip.trans.middleRows(first, count);
  poses.rightCols(motion::kPoseDims - 66).setZero();  // jaw, eyes, fingers: no markers on them
  k.poses = motion::resample_axis_angle(poses, clip.fps, rate_hz);
  k.trans = motion::resample_linear(trans, clip.fps, rate_hz);
  k.betas = clip.betas.head(2);
  const body::BodyModel& body = body::standin_body();
  const ResolvedLayout r = resolve_layout(builtin_layout(layout), body, k.betas);
  k.markers.labels = r.names;
  k.markers.descriptions.assign(r.names.size(), "");
  k.markers.rate_hz = rate_hz;
  k.markers.source_units = "m";
  k.markers.up_axis = 'y';
  k.markers.positions = marker_positions(body, k.betas, r, k.poses, k.trans);
  k.segment = r.joint;
  return k;
}

struct JointError {
  double mean_m = 0.0, max_m = 0.0;
  int worst_joint = -1, worst_frame = -1;
};
// Joints 0-21 (the body: the joints the markers constrain), over every fitted frame. The fit's
// frames may be at another rate than the truth's; `stride` truth frames per fitted frame.
inline JointError joint_error(const KnownTruth& truth, const Eigen::VectorXd& betas, const FrameFits& fits,
                              int stride = 1) {
  const body::BodyModel& body = body::standin_body();
  const motion::RowMatrixXd want = body::joint_positions(body, truth.betas, truth.poses, truth.trans);
  const motion::RowMatrixXd got = body::joint_positions(body, betas, fits.poses, fits.trans);
  JointError e;
  long n = 0;
  for (int t = 0; t < got.rows(); ++t) {
    const int tt = t * stride;
    if (tt >= want.rows()) break;
    for (int j = 0; j < 22; ++j) {
      const double d = (got.block<1, 3>(t, 3 * j) - want.block<1, 3>(tt, 3 * j)).norm();
      e.mean_m += d;
      if (d > e.max_m) e.max_m = d, e.worst_joint = j, e.worst_frame = t;
      ++n;
    }
  }
  e.mean_m /= static_cast<double>(std::max<long>(n, 1));
  return e;
}

}  // namespace sh::mocap::test
