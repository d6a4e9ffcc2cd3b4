// Frame-rate conversion. Output frame k lies at source position u = k * src / dst (in frames);
// it blends source frames floor(u) and floor(u) + 1 by the fraction of u. Rotations are
// blended on the sphere (slerp of unit quaternions), everything else linearly.
#include "sh/motion/resample.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sh/motion/rotation.h"

namespace sh::motion {
namespace {

void require_rates(double src_fps, double dst_fps) {
  if (!(src_fps > 0.0) || !(dst_fps > 0.0) || !std::isfinite(src_fps) ||
      !std::isfinite(dst_fps)) {
    throw std::invalid_argument("resample: frame rates must be positive and finite, got " +
                                std::to_string(src_fps) + " -> " + std::to_string(dst_fps));
  }
}

// The two source frames and the blend weight of the second for output frame k.
struct Tap {
  Eigen::Index i0, i1;
  double f;
};

Tap tap(int k, int frames, double src_fps, double dst_fps) {
  // k * src is an integer for integer rates, so frames that coincide land exactly.
  const double u = static_cast<double>(k) * src_fps / dst_fps;
  const int last = frames - 1;
  Eigen::Index i0 = static_cast<Eigen::Index>(std::floor(u));
  if (i0 >= last) return {last, last, 0.0};  // the 1e-9 slack of the length may reach here
  double f = u - static_cast<double>(i0);
  if (f < 0.0) f = 0.0;
  return {i0, i0 + 1, f};
}

void require_multiple(const RowMatrixXd& m, int width, const char* fn) {
  if (m.cols() % width != 0) {
    throw std::invalid_argument(std::string(fn) + ": expected a multiple of " +
                                std::to_string(width) + " columns, got " +
                                std::to_string(m.cols()));
  }
}

}  // namespace

int resampled_length(int frames, double src_fps, double dst_fps) {
  require_rates(src_fps, dst_fps);
  if (frames <= 0) return 0;
  // The last output time must not pass the last input time; the 1e-9 absorbs rounding in
  // (T-1) * dst / src when it is an integer in exact arithmetic.
  return static_cast<int>(std::floor((frames - 1) * dst_fps / src_fps + 1e-9)) + 1;
}

RowMatrixXd resample_linear(const RowMatrixXd& x, double src_fps, double dst_fps) {
  const int T = static_cast<int>(x.rows());
  const int n = resampled_length(T, src_fps, dst_fps);
  RowMatrixXd out(n, x.cols());
  for (int k = 0; k < n; ++k) {
    const Tap p = tap(k, T, src_fps, dst_fps);
    if (p.f == 0.0) {
      out.row(k) = x.row(p.i0);
    } else {
      out.row(k) = (1.0 - p.f) * x.row(p.i0) + p.f * x.row(p.i1);
    }
  }
  return out;
}

RowMatrixXd resample_quat(const RowMatrixXd& q, double src_fps, double dst_fps) {
  require_multiple(q, 4, "resample_quat");
  const int T = static_cast<int>(q.rows());
  const Eigen::Index J = q.cols() / 4;
  const int n = resampled_length(T, src_fps, dst_fps);
  // Sign continuity: flip each quaternion into the hemisphere of its predecessor so a track
  // that crosses w = 0 stays smooth; slerp then never takes the long way between neighbours.
  RowMatrixXd c(T, q.cols());
  for (Eigen::Index j = 0; j < J; ++j) {
    for (int t = 0; t < T; ++t) {
      Quat v = q.block<1, 4>(t, 4 * j).transpose();
      const double norm = v.norm();
      if (!(norm > 0.0)) {
        throw std::invalid_argument("resample_quat: zero quaternion at frame " +
                                    std::to_string(t) + ", joint " + std::to_string(j));
      }
      v /= norm;
      if (t > 0 && v.dot(c.block<1, 4>(t - 1, 4 * j).transpose()) < 0) v = -v;
      c.block<1, 4>(t, 4 * j) = v.transpose();
    }
  }
  RowMatrixXd out(n, q.cols());
  for (int k = 0; k < n; ++k) {
    const Tap p = tap(k, T, src_fps, dst_fps);
    for (Eigen::Index j = 0; j < J; ++j) {
      if (p.f == 0.0) {
        out.block<1, 4>(k, 4 * j) = c.block<1, 4>(p.i0, 4 * j);
      } else {
        const Quat a = c.block<1, 4>(p.i0, 4 * j).transpose();
        const Quat b = c.block<1, 4>(p.i1, 4 * j).transpose();
        out.block<1, 4>(k, 4 * j) = quat_slerp(a, b, p.f).transpose();
      }
    }
  }
  return out;
}

RowMatrixXd resample_axis_angle(const RowMatrixXd& aa, double src_fps, double dst_fps) {
  require_multiple(aa, 3, "resample_axis_angle");
  return quat_to_axis_angle(resample_quat(axis_angle_to_quat(aa), src_fps, dst_fps));
}

}  // namespace sh::motion
