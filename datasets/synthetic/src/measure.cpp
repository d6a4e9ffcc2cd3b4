#include "sh/synthetic/measure.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

}  // namespace sh::synthetic
