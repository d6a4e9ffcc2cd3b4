#include "sh/retarget/retargeter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"
#include "sh/motion/skeleton.h"

namespace sh::retarget {
namespace {

double smoothstep(double x) {
  x = std::min(1.0, std::max(0.0, x));
  return x * x * (3.0 - 2.0 * x);
}

RobotFrame blend(const RobotFrame& a, const RobotFrame& b, double s) {
  RobotFrame f;
  f.root_pos = a.root_pos + s * (b.root_pos - a.root_pos);
  f.root_rot = motion::quat_slerp(a.root_rot, b.root_rot, s);
  f.dof_pos = a.dof_pos + s * (b.dof_pos - a.dof_pos);
  return f;
}

RobotFrame to_frame(const RobotPose& p) {
  RobotFrame f;
  f.root_pos = p.base_pos;
  f.root_rot = p.base_quat.normalized();
  f.dof_pos = p.q;
  return f;
}

}  // namespace

double lowest_point(const robot::RobotModel& model, const robot::RobotData& data,
                    const std::vector<int>& bodies) {
  double zmin = std::numeric_limits<double>::infinity();
  for (const int b : bodies) {
    const Eigen::Matrix3d& Rb = data.xmat[b];
    if (model.bodies[b].geoms.empty()) {
      zmin = std::min(zmin, data.xpos[b].z());
      continue;
    }
    for (const robot::Geom& g : model.bodies[b].geoms) {
      const Eigen::Vector3d c = data.xpos[b] + Rb * g.pos;
      const Eigen::Matrix3d R = Rb * motion::quat_to_matrix(g.quat);
      double z = c.z();
      switch (g.type) {
        case robot::GeomType::kSphere: z -= g.size[0]; break;
        case robot::GeomType::kCapsule: z -= std::abs(R(2, 2)) * g.size[1] + g.size[0]; break;
        case robot::GeomType::kCylinder:
          z -= std::abs(R(2, 2)) * g.size[1] + g.size[0] * std::sqrt(std::max(0.0, 1.0 - R(2, 2) * R(2, 2)));
          break;
        case robot::GeomType::kBox:
          z -= std::abs(R(2, 0)) * g.size[0] + std::abs(R(2, 1)) * g.size[1] + std::abs(R(2, 2)) * g.size[2];
          break;
      }
      zmin = std::min(zmin, z);
    }
  }
  return zmin;
}

motion::RowMatrixXd RobotMotion::root_pos() const {
  motion::RowMatrixXd m(size(), 3);
  for (int t = 0; t < size(); ++t) m.row(t) = frames[t].root_pos.transpose();
  return m;
}
motion::RowMatrixXd RobotMotion::root_rot() const {
  motion::RowMatrixXd m(size(), 4);
  for (int t = 0; t < size(); ++t) m.row(t) = frames[t].root_rot.transpose();
  return m;
}
motion::RowMatrixXd RobotMotion::dof_pos() const {
  const int n = size() ? static_cast<int>(frames[0].dof_pos.size()) : 0;
  motion::RowMatrixXd m(size(), n);
  for (int t = 0; t < size(); ++t) m.row(t) = frames[t].dof_pos.transpose();
  return m;
}
motion::RowMatrixXd RobotMotion::dof_vel() const {
  const int n = size() ? static_cast<int>(frames[0].dof_vel.size()) : 0;
  motion::RowMatrixXd m(size(), n);
  for (int t = 0; t < size(); ++t) m.row(t) = frames[t].dof_vel.transpose();
  return m;
}

Retargeter::Retargeter(const robot::RobotModel& model, const body::BodyModel& body,
                       const Eigen::VectorXd& betas, const RetargetConfig& config, double input_fps)
    : model_(model), config_(config), human_(body, betas, config), ik_(model, config),
      data_(robot::make_data(model)), in_fps_(input_fps), out_fps_(config.output.fps) {
  if (!(input_fps > 0) || !std::isfinite(input_fps)) throw std::invalid_argument("Retargeter: input fps must be positive");
  for (const std::string& name : config.output.feet) {
    // A foot frame (robot_frames) counts through its parent body's geometry.
    const int b = resolve_body(model, config, name).body;
    if (b < 0) throw Error("robot '" + model.name + "'", "retarget config output.floor.feet names body '" + name + "', which the robot has not");
    if (std::find(feet_.begin(), feet_.end(), b) == feet_.end()) feet_.push_back(b);
  }
  if (config.output.floor && feet_.empty()) {
    throw Error("<retarget config>", "output.floor.feet: needs at least one body when the floor is enabled");
  }
  vel_limit_ = model.velocity_limits();
  stand_q_ = retarget::standing_joints(model, config);
  for (int j = 0; j < model.nq(); ++j) stand_q_[j] = std::min(std::max(stand_q_[j], ik_.lower()[j]), ik_.upper()[j]);
  if (config.output.smoothing == Smoothing::kGaussian) {
    const int L = config.output.radius_frames;
    double sum = 0;
    for (int j = -L; j <= L; ++j) {
      const double w = std::exp(-0.5 * j * j / (config.output.sigma_frames * config.output.sigma_frames));
      weights_.push_back(w);
      sum += w;
    }
    for (double& w : weights_) w /= sum;
  }
  n_trans_in_ = config.output.transitions ? static_cast<int>(std::lround(config.output.transition_in_s * out_fps_)) : 0;
}

int Retargeter::latency_frames() const {
  const int smooth = config_.output.smoothing == Smoothing::kGaussian ? config_.output.radius_frames : 0;
  return smooth + 1 + 1;  // smoothing look-ahead, central difference, resampling bracket
}

RobotFrame Retargeter::standing_pose(const RobotFrame& ref) {
  RobotFrame f;
  const Eigen::Matrix3d R = motion::quat_to_matrix(ref.root_rot);
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  f.root_rot = Quat(std::cos(0.5 * yaw), 0, 0, std::sin(0.5 * yaw));
  if (f.root_rot[0] < 0) f.root_rot = -f.root_rot;
  f.dof_pos = stand_q_;
  f.root_pos = Eigen::Vector3d(ref.root_pos.x(), ref.root_pos.y(), 0.0);
  if (!feet_.empty()) {
    f.root_pos.z() = config_.output.floor_clearance - lowest_foot(f);
  } else {
    f.root_pos.z() = model_.base_pos0.z();
  }
  f.dof_vel = Eigen::VectorXd::Zero(model_.nq());
  return f;
}

double Retargeter::lowest_foot(const RobotFrame& f) {
  robot::forward_kinematics(model_, f.root_pos, f.root_rot, f.dof_pos, &data_);
  return lowest_point(model_, data_, feet_);
}

void Retargeter::push(const motion::RowMatrixXd& poses, const motion::RowMatrixXd& trans, RobotMotion* out) {
  if (finished_) throw std::invalid_argument("Retargeter::push after finish()");
  if (poses.cols() != motion::kPoseDims || trans.cols() != 3 || poses.rows() != trans.rows()) {
    throw std::invalid_argument("Retargeter::push: expected poses (n, 165) and trans (n, 3), got (" +
                                std::to_string(poses.rows()) + ", " + std::to_string(poses.cols()) + ") and (" +
                                std::to_string(trans.rows()) + ", " + std::to_string(trans.cols()) + ")");
  }
  for (Eigen::Index i = 0; i < poses.rows(); ++i) {
    if (!poses.row(i).allFinite() || !trans.row(i).allFinite()) {
      throw std::invalid_argument("Retargeter::push: frame " + std::to_string(n_in_ + i) + " holds non-finite values");
    }
  }
  out->fps = out_fps_;
  for (Eigen::Index i = 0; i < poses.rows(); ++i) {
    const Eigen::Vector3d tr = trans.row(i).transpose();
    if (n_in_ == 0 && config_.canonicalize) human_.canonicalize_from(poses.row(i).data(), tr);
    human_.compute(poses.row(i).data(), tr, &targets_);
    if (n_in_ == 0) pose_ = ik_.initial_pose(targets_);
    ik_.solve(targets_, &pose_, &stats_);
    if (keep_ik_) ik_records_.push_back({pose_, stats_});
    resample_push(pose_, out);
    ++n_in_;
  }
}

void Retargeter::resample_push(const RobotPose& p, RobotMotion* out) {
  const long long i = n_in_;
  if (i == 0) {
    prev_in_ = p;
    smooth_push(to_frame(p), out);
    k_out_ = 1;
    return;
  }
  const RobotFrame a = to_frame(prev_in_), b = to_frame(p);
  for (;;) {
    const double u = static_cast<double>(k_out_) * in_fps_ / out_fps_;
    if (u > static_cast<double>(i) + 1e-9) break;
    const double frac = std::min(1.0, std::max(0.0, u - static_cast<double>(i - 1)));
    smooth_push(blend(a, b, frac), out);
    ++k_out_;
  }
  prev_in_ = p;
}

void Retargeter::smooth_push(const RobotFrame& f, RobotMotion* out) {
  switch (config_.output.smoothing) {
    case Smoothing::kNone:
      post_push(f, out);
      return;
    case Smoothing::kEma: {
      if (s_received_ == 0) {
        ema_ = f;
      } else {
        const double a = config_.output.ema_alpha;
        ema_.root_pos = a * f.root_pos + (1 - a) * ema_.root_pos;
        ema_.dof_pos = a * f.dof_pos + (1 - a) * ema_.dof_pos;
        ema_.root_rot = motion::quat_slerp(ema_.root_rot, f.root_rot, a);
      }
      ++s_received_;
      post_push(ema_, out);
      return;
    }
    case Smoothing::kGaussian: {
      const int L = config_.output.radius_frames;
      sbuf_.push_back(f);
      ++s_received_;
      while (s_emitted_ + L < s_received_) smooth_emit(static_cast<int>(s_emitted_++), out);
      while (sbuf_base_ < s_emitted_ - L) {
        sbuf_.pop_front();
        ++sbuf_base_;
      }
      return;
    }
  }
}

void Retargeter::smooth_emit(int m, RobotMotion* out) {
  const int L = config_.output.radius_frames;
  const long long last = s_received_ - 1;
  const RobotFrame& centre = sbuf_[m - sbuf_base_];
  RobotFrame f;
  f.root_pos.setZero();
  f.dof_pos = Eigen::VectorXd::Zero(centre.dof_pos.size());
  Quat q = Quat::Zero();
  for (int j = -L; j <= L; ++j) {
    const long long idx = std::min<long long>(std::max<long long>(m + j, 0), last);
    const RobotFrame& x = sbuf_[idx - sbuf_base_];
    const double w = weights_[j + L];
    f.root_pos += w * x.root_pos;
    f.dof_pos += w * x.dof_pos;
    q += (x.root_rot.dot(centre.root_rot) < 0 ? -w : w) * x.root_rot;
  }
  f.root_rot = q.normalized();
  post_push(f, out);
}

void Retargeter::post_push(RobotFrame f, RobotMotion* out) {
  if (n_post_ == 0) {
    if (config_.output.floor) floor_offset_ = config_.output.floor_clearance - lowest_foot(f);
    RobotFrame shifted = f;
    shifted.root_pos.z() += floor_offset_;
    if (n_trans_in_ > 0) stand_in_ = standing_pose(shifted);
  }
  f.root_pos.z() += floor_offset_;
  if (n_post_ < n_trans_in_) f = blend(stand_in_, f, smoothstep(static_cast<double>(n_post_) / n_trans_in_));
  last_post_ = f;
  ++n_post_;
  final_push(std::move(f), out);
}

void Retargeter::final_push(RobotFrame f, RobotMotion* out) {
  const int nq = model_.nq();
  if (have_final_ && config_.output.velocity_clamp) {
    for (int j = 0; j < nq; ++j) {
      const double lim = config_.output.velocity_fraction * vel_limit_[j] / out_fps_;
      if (!std::isfinite(lim)) continue;
      const double d = std::min(std::max(f.dof_pos[j] - q_prev_[j], -lim), lim);
      f.dof_pos[j] = q_prev_[j] + d;
    }
  }
  q_prev_ = f.dof_pos;
  have_final_ = true;
  if (config_.output.floor) {
    const double z = lowest_foot(f);
    if (config_.output.floor_per_frame || z < config_.output.floor_clearance) {
      f.root_pos.z() += config_.output.floor_clearance - z;
    }
  }
  if (f.root_rot[0] < 0) f.root_rot = -f.root_rot;
  vbuf_.push_back(std::move(f));
  ++n_final_;
  velocity_emit(out, false);
}

void Retargeter::velocity_emit(RobotMotion* out, bool last) {
  if (!last) {
    if (n_final_ == 2) {
      RobotFrame f = vbuf_[0];
      f.dof_vel = (vbuf_[1].dof_pos - vbuf_[0].dof_pos) * out_fps_;
      out->frames.push_back(std::move(f));
    } else if (vbuf_.size() == 3) {
      RobotFrame f = vbuf_[1];
      f.dof_vel = (vbuf_[2].dof_pos - vbuf_[0].dof_pos) * (0.5 * out_fps_);
      out->frames.push_back(std::move(f));
      vbuf_.pop_front();
    }
    return;
  }
  if (vbuf_.empty()) return;
  RobotFrame f = vbuf_.back();
  if (vbuf_.size() == 1) {
    f.dof_vel = Eigen::VectorXd::Zero(f.dof_pos.size());
  } else {
    f.dof_vel = (vbuf_.back().dof_pos - vbuf_[vbuf_.size() - 2].dof_pos) * out_fps_;
  }
  out->frames.push_back(std::move(f));
  vbuf_.clear();
}

void Retargeter::finish(RobotMotion* out) {
  if (finished_) throw std::invalid_argument("Retargeter::finish called twice");
  finished_ = true;
  out->fps = out_fps_;
  if (config_.output.smoothing == Smoothing::kGaussian) {
    while (s_emitted_ < s_received_) smooth_emit(static_cast<int>(s_emitted_++), out);
  }
  if (config_.output.transitions && n_post_ > 0) {
    const RobotFrame stand = standing_pose(last_post_);
    const int n = static_cast<int>(std::lround(config_.output.transition_out_s * out_fps_));
    const RobotFrame from = last_post_;
    for (int j = 1; j <= n; ++j) final_push(blend(from, stand, smoothstep(static_cast<double>(j) / n)), out);
  }
  velocity_emit(out, true);
}

ClipResult retarget_clip(const robot::RobotModel& model, const body::BodyModel& body,
                         const Eigen::VectorXd& betas, const motion::RowMatrixXd& poses,
                         const motion::RowMatrixXd& trans, double fps, const RetargetConfig& config,
                         int chunk, const std::function<void(int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Retargeter r(model, body, betas, config, fps);
  ClipResult res;
  const Eigen::Index T = poses.rows();
  if (chunk <= 0 && !progress) {
    r.push(poses, trans, &res.motion);
  } else {
    const Eigen::Index step = chunk > 0 ? chunk : 128;
    for (Eigen::Index s = 0; s < T; s += step) {
      const Eigen::Index n = std::min<Eigen::Index>(step, T - s);
      r.push(poses.middleRows(s, n), trans.middleRows(s, n), &res.motion);
      if (progress) progress(static_cast<int>(s + n));
    }
  }
  r.finish(&res.motion);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.ik = r.ik_records();
  res.human_height = r.human().height();
  res.scale_ratio = r.human().ratio();
  return res;
}

}  // namespace sh::retarget
