// Reference files and the 50 Hz reference queue.
#include "sh/control/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/io/npy.h"
#include "sh/motion/rotation.h"
#include "sh/robot/g1.h"
#include "sh/robot/kinematics.h"

namespace sh::control {
namespace {

bool all_finite(const motion::RowMatrixXd& m) { return m.allFinite(); }

motion::RowMatrixXd central_diff(const motion::RowMatrixXd& x, double fps) {
  const int T = static_cast<int>(x.rows());
  motion::RowMatrixXd v = motion::RowMatrixXd::Zero(T, x.cols());
  if (T < 2) return v;
  for (int t = 0; t < T; ++t) {
    const int a = std::max(0, t - 1), b = std::min(T - 1, t + 1);
    v.row(t) = (x.row(b) - x.row(a)) * (fps / (b - a));
  }
  return v;
}

double smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
double smooth_rate(double x) {  // d smooth / dx
  if (x <= 0 || x >= 1) return 0;
  return 6 * x * (1 - x);
}

}  // namespace

ReferenceStance reference_stance(const ReferenceMotion& m, const robot::RobotModel& model) {
  const int foot[2] = {model.body_index(robot::kG1FootBodies[0]), model.body_index(robot::kG1FootBodies[1])};
  if (foot[0] < 0 || foot[1] < 0) throw std::invalid_argument("reference_stance: the model has no G1 ankle-roll links");
  robot::RobotData data = robot::make_data(model);
  ReferenceStance st;
  st.stance_width_min_m = std::numeric_limits<double>::infinity();
  Eigen::Vector3d first[2], prev[2];
  double tilt_sq = 0;
  long moving = 0;
  for (int t = 0; t < m.frames(); ++t) {
    robot::forward_kinematics(model, m.root_pos.row(t).transpose(), m.root_rot.row(t).transpose(),
                              m.dof_pos.row(t).transpose(), &data);
    Eigen::Vector3d sole[2];
    for (int i = 0; i < 2; ++i) {
      const double tilt = std::acos(std::clamp(data.xmat[foot[i]](2, 2), -1.0, 1.0));
      tilt_sq += tilt * tilt;
      st.foot_tilt_max_rad = std::max(st.foot_tilt_max_rad, tilt);
      sole[i] = data.xpos[foot[i]] + data.xmat[foot[i]] * robot::kG1SoleCentre;
      if (t == 0) first[i] = sole[i];
      st.foot_travel_max_m = std::max(st.foot_travel_max_m, (sole[i] - first[i]).head<2>().norm());
      if (t > 0 && (sole[i] - prev[i]).head<2>().norm() * m.fps > 0.15) ++moving;
      prev[i] = sole[i];
    }
    const double width = (sole[0] - sole[1]).head<2>().norm();
    st.stance_width_min_m = std::min(st.stance_width_min_m, width);
    st.stance_width_max_m = std::max(st.stance_width_max_m, width);
  }
  if (m.frames() > 0) {
    st.foot_tilt_rms_rad = std::sqrt(tilt_sq / (2.0 * m.frames()));
    st.foot_moving_share = moving / (2.0 * m.frames());
  } else {
    st.stance_width_min_m = 0;
  }
  return st;
}

ReferenceMotion resample_reference(const ReferenceMotion& in, double fps) {
  if (!(fps > 0)) throw std::invalid_argument("fps must be > 0");
  if (std::abs(in.fps - fps) < 1e-9 || in.frames() == 0) {
    ReferenceMotion out = in;
    out.fps = fps;
    return out;
  }
  const int T = in.frames();
  const double duration = (T - 1) / in.fps;
  const int N = static_cast<int>(std::floor(duration * fps + 1e-9)) + 1;  // never extrapolated
  ReferenceMotion out;
  out.fps = fps;
  out.dof_pos.resize(N, in.dof_pos.cols());
  out.root_pos.resize(N, 3);
  out.root_rot.resize(N, 4);
  for (int k = 0; k < N; ++k) {
    const double src = k / fps * in.fps;
    const int a = std::min(T - 1, static_cast<int>(std::floor(src)));
    const int b = std::min(T - 1, a + 1);
    const double w = src - a;
    out.dof_pos.row(k) = (1 - w) * in.dof_pos.row(a) + w * in.dof_pos.row(b);
    out.root_pos.row(k) = (1 - w) * in.root_pos.row(a) + w * in.root_pos.row(b);
    const motion::Quat qa = in.root_rot.row(a).transpose(), qb = in.root_rot.row(b).transpose();
    out.root_rot.row(k) = motion::quat_slerp(qa, qb, w).transpose();
  }
  out.dof_vel = central_diff(out.dof_pos, fps);
  return out;
}

ReferenceMotion read_reference_npz(const std::filesystem::path& path, const robot::RobotModel& model, double fps) {
  const std::string where = path.string();
  if (!std::filesystem::is_regular_file(path)) throw sh::Error(where, "no such reference file");
  const io::NpzFile npz = io::read_npz(path);
  const int n = model.nq();
  ReferenceMotion m;
  if (!npz.has("dof_pos")) throw sh::Error(where, "missing array 'dof_pos' (expected a robot reference: fps, dof_pos (T,nq), ...)");
  if (!npz.has("fps")) throw sh::Error(where, "missing array 'fps'");
  m.fps = npz.at("fps").to_scalar();
  if (!(m.fps > 0 && m.fps < 10000)) throw sh::Error(where, "fps must be a positive rate, got " + std::to_string(m.fps));
  io::require_shape(npz.at("dof_pos"), {-1, n}, where, "dof_pos");
  motion::RowMatrixXd pos = npz.at("dof_pos").to_matrix();
  const int T = static_cast<int>(pos.rows());
  if (T < 2) throw sh::Error(where, "needs at least 2 frames, has " + std::to_string(T));
  // Column order: joint_names when present, else hardware order.
  std::vector<int> col(n);
  for (int j = 0; j < n; ++j) col[j] = j;
  if (npz.has("joint_names")) {
    const std::vector<std::string> names = npz.at("joint_names").to_strings();
    if (static_cast<int>(names.size()) != n)
      throw sh::Error(where, "joint_names has " + std::to_string(names.size()) + " names, the robot has " + std::to_string(n) + " joints");
    for (int j = 0; j < n; ++j) {
      const int k = model.joint_index(names[j]);
      if (k < 0) throw sh::Error(where, "joint_names: '" + names[j] + "' is not a joint of " + model.name);
      col[k] = j;
    }
  }
  auto reorder = [&](const motion::RowMatrixXd& x) {
    motion::RowMatrixXd y(x.rows(), n);
    for (int j = 0; j < n; ++j) y.col(j) = x.col(col[j]);
    return y;
  };
  m.dof_pos = reorder(pos);
  if (npz.has("dof_vel")) {
    io::require_shape(npz.at("dof_vel"), {T, n}, where, "dof_vel");
    m.dof_vel = reorder(npz.at("dof_vel").to_matrix());
  } else {
    m.dof_vel = central_diff(m.dof_pos, m.fps);
  }
  if (npz.has("root_pos")) {
    io::require_shape(npz.at("root_pos"), {T, 3}, where, "root_pos");
    m.root_pos = npz.at("root_pos").to_matrix();
  } else {
    m.root_pos = motion::RowMatrixXd::Zero(T, 3);
  }
  if (npz.has("root_rot")) {
    io::require_shape(npz.at("root_rot"), {T, 4}, where, "root_rot");
    m.root_rot = npz.at("root_rot").to_matrix();
  } else {
    m.root_rot = motion::RowMatrixXd::Zero(T, 4);
    m.root_rot.col(0).setOnes();
  }
  for (const auto* x : {&m.dof_pos, &m.dof_vel, &m.root_pos, &m.root_rot})
    if (!all_finite(*x)) throw sh::Error(where, "holds NaN or infinite values");
  for (int t = 0; t < T; ++t) {
    const double norm = m.root_rot.row(t).norm();
    if (norm < 0.5 || norm > 1.5) throw sh::Error(where, "root_rot row " + std::to_string(t) + " is not a unit quaternion (w x y z)");
    m.root_rot.row(t) /= norm;
  }
  return resample_reference(m, fps);
}

const char* mode_name(QueueMode m) {
  switch (m) {
    case QueueMode::kIdle: return "idle";
    case QueueMode::kEntering: return "entering";
    case QueueMode::kTracking: return "tracking";
    case QueueMode::kLeaving: return "leaving";
  }
  return "?";
}

ReferenceQueue::ReferenceQueue(Eigen::VectorXd default_q, QueueOptions options)
    : default_q_(std::move(default_q)), options_(options) {
  if (!(options_.fps > 0) || options_.window < 1 || options_.window_step < 1)
    throw std::invalid_argument("ReferenceQueue: fps > 0, window >= 1 and window_step >= 1 required");
  from_ = default_q_;
  last_output_.q = default_q_;
  last_output_.dq = Eigen::VectorXd::Zero(default_q_.size());
  last_stream_ = last_output_;
}

void ReferenceQueue::push(const ReferenceMotion& motion, int begin, int end) {
  if (motion.dof_pos.cols() != default_q_.size())
    throw std::invalid_argument("ReferenceQueue::push: reference has " + std::to_string(motion.dof_pos.cols()) +
                                " joints, expected " + std::to_string(default_q_.size()));
  if (end < 0) end = motion.frames();
  begin = std::clamp(begin, 0, motion.frames());
  end = std::clamp(end, begin, motion.frames());
  for (int t = begin; t < end; ++t) {
    Stored s;
    s.frame.q = motion.dof_pos.row(t).transpose();
    s.frame.dq = motion.dof_vel.row(t).transpose();
    s.frame.root_pos = motion.root_pos.row(t).transpose();
    s.frame.root_rot = motion.root_rot.row(t).transpose();
    s.chunk_start = t == begin;
    frames_.push_back(std::move(s));
  }
}

void ReferenceQueue::push_frame(const RefFrame& frame) {
  if (frame.q.size() != default_q_.size() || frame.dq.size() != default_q_.size())
    throw std::invalid_argument("ReferenceQueue::push_frame: wrong joint count");
  Stored s;
  s.frame = frame;
  s.chunk_start = true;
  frames_.push_back(s);
}

RefFrame ReferenceQueue::stream_frame(int k) const {
  if (frames_.empty()) return last_stream_;
  return frames_[std::min<std::size_t>(k, frames_.size() - 1)].frame;
}

RefFrame ReferenceQueue::blended(int k) const {
  const double t = static_cast<double>(now_ + k - blend_t0_) / options_.fps;
  switch (mode_) {
    case QueueMode::kIdle: {
      RefFrame f = last_stream_;
      f.q = default_q_;
      f.dq.setZero();
      return f;
    }
    case QueueMode::kTracking: return stream_frame(k);
    case QueueMode::kEntering:
    case QueueMode::kLeaving: {
      RefFrame target;
      if (mode_ == QueueMode::kEntering) {
        target = stream_frame(k);
      } else {
        target = last_stream_;
        target.q = default_q_;
        target.dq.setZero();
      }
      const double x = blend_len_ > 0 ? t / blend_len_ : 1.0;
      const double s = smooth(x);
      const double ds = blend_len_ > 0 ? smooth_rate(x) / blend_len_ : 0.0;
      RefFrame f = target;
      f.q = from_ + s * (target.q - from_);
      f.root_rot = motion::quat_slerp(from_rot_, target.root_rot, s);
      f.dq = s * target.dq + ds * (target.q - from_);
      return f;
    }
  }
  return last_output_;
}

QueueOutput ReferenceQueue::tick() {
  QueueOutput out;
  auto start_blend = [&](QueueMode mode, const Eigen::VectorXd& from, double len) {
    mode_ = mode;
    from_ = from;
    from_rot_ = last_output_.root_rot;
    blend_t0_ = now_;
    blend_len_ = len;
  };
  if ((mode_ == QueueMode::kIdle || mode_ == QueueMode::kLeaving) && !frames_.empty())
    start_blend(QueueMode::kEntering, last_output_.q, options_.blend_in_s);
  // Delay: how far playback lags the newest chunk, i.e. the older frames still queued in front
  // of it. Too many: drop them and jump to the newest chunk (with a short blend).
  std::size_t newest = 0;
  for (std::size_t i = frames_.size(); i-- > 1;)
    if (frames_[i].chunk_start) {
      newest = i;
      break;
    }
  if ((mode_ == QueueMode::kTracking || mode_ == QueueMode::kEntering) && newest > 0 &&
      newest / options_.fps > options_.max_delay_s) {
    last_stream_ = frames_[newest - 1].frame;
    frames_.erase(frames_.begin(), frames_.begin() + static_cast<long>(newest));
    start_blend(QueueMode::kEntering, last_output_.q, options_.jump_blend_s);
    out.jumped = true;
    ++jumps_;
    newest = 0;
  }
  if ((mode_ == QueueMode::kTracking || mode_ == QueueMode::kEntering) && frames_.empty())
    start_blend(QueueMode::kLeaving, last_stream_.q, options_.blend_out_s);
  out.backlog_s = newest / options_.fps;
  out.window.reserve(options_.window);
  for (int i = 0; i < options_.window; ++i) out.window.push_back(blended(i * options_.window_step));
  out.mode = mode_;
  if (!frames_.empty() && (mode_ == QueueMode::kTracking || mode_ == QueueMode::kEntering)) {
    last_stream_ = frames_.front().frame;
    frames_.pop_front();
  }
  ++now_;
  const double elapsed = static_cast<double>(now_ - blend_t0_) / options_.fps;
  if (mode_ == QueueMode::kEntering && elapsed >= blend_len_) mode_ = QueueMode::kTracking;
  if (mode_ == QueueMode::kLeaving && elapsed >= blend_len_) mode_ = QueueMode::kIdle;
  last_output_ = out.window[0];
  return out;
}

}  // namespace sh::control
