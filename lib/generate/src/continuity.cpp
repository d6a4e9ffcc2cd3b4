#include "sh/generate/continuity.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <stdexcept>

#include "sh/body/forward.h"
#include "sh/motion/frame333.h"

namespace sh::generate {

ContinuityMeter::ContinuityMeter(const body::BodyModel& body, int hop, int seed_frames, double fps)
    : body_(body), hop_(hop), seed_frames_(seed_frames), fps_(fps), betas_(Eigen::VectorXd::Zero(10)) {}

namespace {
constexpr int64_t kReach = 2;  // steps within this many frames of a chunk boundary are its
}  // namespace

bool ContinuityMeter::is_join_step(int64_t frame) const {
  // The step onto the first frame of window i's new tokens (frame i hop + seed_frames).
  return frame >= hop_ && (frame - seed_frames_) % hop_ == 0;
}

void ContinuityMeter::add(const MotionWindow& w) {
  if (w.first_frame != next_frame_) throw std::invalid_argument("ContinuityMeter: windows must come in order");
  if (w.frames.rows() == 0) return;
  const motion::DecodedFrames d = motion::decode_frames(w.frames);
  const motion::RowMatrixXd joints =
      body::joint_positions(body_, betas_, d.poses, motion::RowMatrixXd::Zero(d.poses.rows(), 3));
  for (Eigen::Index t = 0; t < joints.rows(); ++t) {
    const int64_t frame = w.first_frame + t;
    if (frame > 0) {
      const Eigen::RowVectorXd prev = t > 0 ? Eigen::RowVectorXd(joints.row(t - 1)) : last_;
      double peak = 0;
      for (int j = 0; j < joints.cols() / 3; ++j) {
        peak = std::max(peak, (joints.row(t).segment<3>(3 * j) - prev.segment<3>(3 * j)).norm() * fps_);
      }
      const bool chunk = w.first_frame > 0 && std::abs(frame - w.first_frame) <= kReach;
      const bool join = is_join_step(frame);
      if (join && peak > seams_.worst_join_speed) {
        seams_.worst_join_speed = peak;
        seams_.worst_join_frame = frame;
      }
      if (chunk && peak > seams_.worst_chunk_speed) {
        seams_.worst_chunk_speed = peak;
        seams_.worst_chunk_frame = frame;
      }
      if (join) join_speeds_.push_back(static_cast<float>(peak));
      if (frame == w.first_frame) ++seams_.chunks;
      if (!join && !chunk) inside_.push_back(static_cast<float>(peak));
    }
  }
  last_ = joints.row(joints.rows() - 1);
  next_frame_ = w.first_frame + w.frames.rows();
}

ContinuityResult ContinuityMeter::result() const {
  ContinuityResult r = seams_;
  r.joins = static_cast<int>(join_speeds_.size());
  if (r.joins > 0) r.mean_join_speed = std::accumulate(join_speeds_.begin(), join_speeds_.end(), 0.0) / r.joins;
  if (inside_.empty()) return r;
  std::vector<float> s = inside_;
  const size_t k = std::min(s.size() - 1, static_cast<size_t>(0.99 * double(s.size())));
  std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(k), s.end());
  r.p99_inside = s[k];
  for (float v : join_speeds_) r.joins_above_p99 += v > r.p99_inside;
  double sum = 0, mx = 0;
  for (float v : inside_) {
    sum += v;
    mx = std::max<double>(mx, v);
  }
  r.mean_inside = sum / double(inside_.size());
  r.max_inside = mx;
  return r;
}

}  // namespace sh::generate
