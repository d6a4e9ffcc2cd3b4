#include "sh/synthetic/measure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Geometry>

#include "sh/motion/rotation.h"

namespace sh::synthetic {

std::vector<double> joint_speed(const motion::RowMatrixXd& joints, int joint, double fps) {
  const Eigen::Index T = joints.rows();
  std::vector<double> v(static_cast<size_t>(T), 0.0);
  if (T < 2) return v;
  auto p = [&](Eigen::Index t) { return Eigen::Vector3d(joints.block<1, 3>(t, 3 * joint).transpose()); };
  for (Eigen::Index t = 0; t < T; ++t) {
    const Eigen::Index a = std::max<Eigen::Index>(0, t - 1), b = std::min<Eigen::Index>(T - 1, t + 1);
    v[static_cast<size_t>(t)] = (p(b) - p(a)).norm() * fps / static_cast<double>(b - a);
  }
  return v;
}

std::vector<double> detect_strokes(const std::vector<double>& speed, double fps, const StrokeDetectOptions& o) {
  std::vector<double> out;
  const int T = static_cast<int>(speed.size());
  if (T < 3) return out;
  std::vector<double> sorted = speed;
  std::sort(sorted.begin(), sorted.end());
  const double p95 = sorted[static_cast<size_t>(0.95 * (T - 1))];
  const double peak_floor = std::max(o.min_peak_m_s, o.peak_ratio * p95);
  const int window = std::max(1, static_cast<int>(std::lround(o.window_s * fps)));
  for (int t = 1; t + 1 < T; ++t) {
    if (!(speed[t] <= speed[t - 1] && speed[t] < speed[t + 1])) continue;
    double peak = 0;
    for (int k = std::max(0, t - window); k < t; ++k) peak = std::max(peak, speed[k]);
    if (peak < peak_floor || speed[t] > o.depth * peak) continue;
    // Parabola through (t-1, t, t+1): vertex offset in frames, within half a frame.
    const double a = speed[t - 1], b = speed[t], c = speed[t + 1];
    const double den = a - 2 * b + c;
    const double off = den > 1e-12 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
    out.push_back((t + off) / fps);
  }
  return out;
}

double nearest_distance(double t, const std::vector<double>& sorted) {
  if (sorted.empty()) return std::numeric_limits<double>::infinity();
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t);
  double d = std::numeric_limits<double>::infinity();
  if (it != sorted.end()) d = std::abs(*it - t);
  if (it != sorted.begin()) d = std::min(d, std::abs(*(it - 1) - t));
  return d;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n), v.end());
  const double hi = v[n];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n)));
}

Clearance torso_clearance(const motion::RowMatrixXd& joints) {
  Clearance c;
  for (Eigen::Index t = 0; t < joints.rows(); ++t) {
    const Eigen::Vector3d a = joints.block<1, 3>(t, 0).transpose();       // pelvis
    const Eigen::Vector3d b = joints.block<1, 3>(t, 3 * 12).transpose();  // neck
    const Eigen::Vector3d axis = b - a;
    const double len2 = axis.squaredNorm();
    if (len2 < 1e-12) continue;
    for (int j = 18; j <= 21; ++j) {
      const Eigen::Vector3d p = joints.block<1, 3>(t, 3 * j).transpose();
      const double s = (p - a).dot(axis) / len2;
      if (s < 0 || s > 1) continue;
      const double d = (p - (a + s * axis)).norm();
      if (d < c.distance) {
        c.distance = d;
        c.frame = static_cast<int>(t);
        c.joint = j;
      }
    }
  }
  return c;
}

PoseRanges pose_ranges(const motion::RowMatrixXd& poses, double fps) {
  PoseRanges r;
  const Eigen::Index T = poses.rows();
  for (Eigen::Index t = 0; t < T; ++t) {
    for (int j = 0; j < 55; ++j) {
      const double angle = poses.block<1, 3>(t, 3 * j).norm();
      if (angle > r.max_angle) {
        r.max_angle = angle;
        r.max_angle_joint = j;
      }
      if (j == 18 || j == 19) r.max_elbow = std::max(r.max_elbow, angle);
      if (t > 0 && j <= 21) {
        // Relative rotation between consecutive frames: its angle per frame time.
        const Eigen::Matrix3d a = motion::axis_angle_to_matrix(Eigen::Vector3d(poses.block<1, 3>(t - 1, 3 * j).transpose()));
        const Eigen::Matrix3d b = motion::axis_angle_to_matrix(Eigen::Vector3d(poses.block<1, 3>(t, 3 * j).transpose()));
        const double w = Eigen::AngleAxisd(a.transpose() * b).angle() * fps;
        if (w > r.max_angular_speed) {
          r.max_angular_speed = w;
          r.max_speed_joint = j;
        }
      }
    }
  }
  return r;
}

namespace {

double mean_speed(const motion::RowMatrixXd& joints, const std::vector<int>& group, double fps) {
  double sum = 0;
  Eigen::Index n = 0;
  for (Eigen::Index t = 1; t < joints.rows(); ++t) {
    for (int j : group) sum += (joints.row(t).segment<3>(3 * j) - joints.row(t - 1).segment<3>(3 * j)).norm();
    n += static_cast<Eigen::Index>(group.size());
  }
  return n > 0 ? sum * fps / static_cast<double>(n) : 0.0;
}

}  // namespace

MotionStats motion_stats(const motion::RowMatrixXd& joints, double fps) {
  MotionStats s;
  s.frames = static_cast<int>(joints.rows());
  s.fps = fps;
  if (s.frames < 3) return s;
  const Eigen::RowVectorXd mean = joints.colwise().mean();
  s.l1_diversity = (joints.rowwise() - mean).cwiseAbs().sum() / s.frames;
  s.wrist_speed = mean_speed(joints, {20, 21}, fps);
  s.torso_speed = mean_speed(joints, {3, 6, 9}, fps);
  s.head_speed = mean_speed(joints, {12, 15}, fps);
  s.shoulder_speed = mean_speed(joints, {13, 14, 16, 17}, fps);
  s.elbow_speed = mean_speed(joints, {18, 19}, fps);
  std::vector<int> fingers(30);
  std::iota(fingers.begin(), fingers.end(), 25);
  s.finger_speed = mean_speed(joints, fingers, fps);
  const std::vector<double> left = joint_speed(joints, 20, fps), right = joint_speed(joints, 21, fps);
  std::vector<double> holds;
  int still = 0, run = 0;
  const int min_run = static_cast<int>(std::ceil(kMinHold * fps));
  for (int t = 0; t <= s.frames; ++t) {
    const bool is_still = t < s.frames && std::max(left[t], right[t]) < kStillSpeed;
    still += is_still;
    if (is_still) {
      ++run;
      continue;
    }
    if (run >= min_run) holds.push_back(run / fps);
    run = 0;
  }
  s.still_fraction = static_cast<double>(still) / s.frames;
  s.holds = static_cast<int>(holds.size());
  s.hold_median_s = holds.empty() ? 0.0 : median(holds);
  std::vector<double> periods;
  int strokes = 0;
  for (const std::vector<double>* v : {&left, &right}) {
    const std::vector<double> st = detect_strokes(*v, fps);
    strokes += static_cast<int>(st.size());
    for (size_t k = 1; k < st.size(); ++k) periods.push_back(st[k] - st[k - 1]);
  }
  s.strokes_per_s = strokes * fps / s.frames;
  s.stroke_period_median_s = periods.empty() ? 0.0 : median(periods);
  return s;
}

MotionStats pool_stats(const std::vector<MotionStats>& clips) {
  MotionStats p;
  double w = 0;
  std::vector<double> hold_medians, period_medians;
  for (const MotionStats& c : clips) {
    const double f = c.frames;
    w += f;
    p.frames += c.frames;
    p.fps = c.fps;
    p.l1_diversity += f * c.l1_diversity;
    p.wrist_speed += f * c.wrist_speed;
    p.torso_speed += f * c.torso_speed;
    p.head_speed += f * c.head_speed;
    p.shoulder_speed += f * c.shoulder_speed;
    p.elbow_speed += f * c.elbow_speed;
    p.finger_speed += f * c.finger_speed;
    p.still_fraction += f * c.still_fraction;
    p.strokes_per_s += f * c.strokes_per_s;
    p.holds += c.holds;
    if (c.holds > 0) hold_medians.push_back(c.hold_median_s);
    if (c.stroke_period_median_s > 0) period_medians.push_back(c.stroke_period_median_s);
  }
  if (w <= 0) return p;
  for (double* x : {&p.l1_diversity, &p.wrist_speed, &p.torso_speed, &p.head_speed, &p.shoulder_speed,
                    &p.elbow_speed, &p.finger_speed, &p.still_fraction, &p.strokes_per_s}) {
    *x /= w;
  }
  p.hold_median_s = hold_medians.empty() ? 0.0 : median(hold_medians);
  p.stroke_period_median_s = period_medians.empty() ? 0.0 : median(period_medians);
  return p;
}

}  // namespace sh::synthetic
