#include "sh/retarget/ik.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"

namespace sh::retarget {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return K;
}

// Inverse right Jacobian of SO(3): log(exp(phi) exp(d)) = phi + Jr^-1(phi) d + O(d^2).
Eigen::Matrix3d inv_right_jacobian(const Eigen::Vector3d& phi) {
  const double th = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  double c;
  if (th < 1e-4) {
    c = 1.0 / 12.0 + th * th / 720.0;
  } else {
    const double s = std::sin(th);
    c = std::abs(s) < 1e-12 ? 1.0 / (th * th)
                            : 1.0 / (th * th) - (1.0 + std::cos(th)) / (2.0 * th * s);
  }
  return Eigen::Matrix3d::Identity() + 0.5 * K + c * K * K;
}

}  // namespace

IkSolver::IkSolver(const robot::RobotModel& model, const RetargetConfig& config)
    : model_(model), s_(config.ik), nq_(model.nq()), nv_(model.nv()),
      nt_(static_cast<int>(config.match.size())) {
  const std::string where = "robot '" + model.name + "'";
  for (int t = 0; t < nt_; ++t) {
    const MatchEntry& m = config.match[t];
    const BodyPoint bp = resolve_body(model, config, m.robot_body);
    if (bp.body < 0) {
      throw Error(where, "retarget config matches body '" + m.robot_body +
                             "', which the robot has not (nor a robot_frames entry on one of its bodies)");
    }
    body_.push_back(bp.body);
    offset_.push_back(bp.offset);
    wp_.push_back(m.pos_weight);
    wr_.push_back(m.rot_weight);
    if (m.human_joint == config.human_root) root_task_ = t;
  }
  if (model.body_index(config.robot_root) != 0) {
    throw Error(where, "robot_root '" + config.robot_root + "' is not the floating base");
  }
  lo_q_ = model.lower_limits();
  hi_q_ = model.upper_limits();
  for (const auto& [name, lim] : config.ik_joint_limits) {
    const int j = model.joint_index(name);
    if (j < 0) throw Error(where, "retarget config ik_joint_limits names joint '" + name + "', which the robot has not");
    lo_q_[j] = std::max(lo_q_[j], lim[0]);
    hi_q_[j] = std::min(hi_q_[j], lim[1]);
    if (!(lo_q_[j] < hi_q_[j])) throw Error(where, "ik_joint_limits for '" + name + "' leave no range");
  }
  q0_ = Eigen::VectorXd::Zero(nq_);
  if (s_.initial_qpos_gmr) {
    for (const auto& [name, v] : config.robot_initial_qpos) {
      const int j = model.joint_index(name);
      if (j < 0) throw Error(where, "robot_initial_qpos names joint '" + name + "', which the robot has not");
      q0_[j] = v;
    }
  }
  // A start outside the limits would make the first box infeasible: clamp it in.
  for (int j = 0; j < nq_; ++j) q0_[j] = std::min(std::max(q0_[j], lo_q_[j]), hi_q_[j]);

  data_ = robot::make_data(model);
  J_.resize(6, nv_);
  A_.resize(6 * nt_, nv_);
  e_.resize(6 * nt_);
  WA_.resize(6 * nt_, nv_);
  We_.resize(6 * nt_);
  H_.resize(nv_, nv_);
  g_.resize(nv_);
  lo_.resize(nv_);
  hi_.resize(nv_);
  dq_.resize(nv_);
  qp_.resize(nv_);
}

RobotPose IkSolver::initial_pose(const TargetFrame& first) const {
  RobotPose p;
  p.q = q0_;
  p.base_pos = model_.base_pos0;
  p.base_quat = model_.base_quat0;
  if (s_.first_frame_base_at_target) {
    p.base_pos = first.pos[root_task_];
    p.base_quat = motion::matrix_to_quat(first.rot[root_task_]);
  }
  return p;
}

void IkSolver::evaluate(const TargetFrame& t, const RobotPose& pose) {
  robot::forward_kinematics(model_, pose.base_pos, pose.base_quat, pose.q, &data_);
  for (int i = 0; i < nt_; ++i) {
    const int b = body_[i];
    e_.segment<3>(6 * i) = t.pos[i] - (data_.xpos[b] + data_.xmat[b] * offset_[i]);
    e_.segment<3>(6 * i + 3) = motion::matrix_to_axis_angle(t.rot[i] * data_.xmat[b].transpose());
  }
}

void IkSolver::linearise() {
  for (int i = 0; i < nt_; ++i) {
    if (offset_[i].isZero()) {
      robot::body_jacobian(model_, data_, body_[i], J_);
    } else {
      robot::frame_jacobian(model_, data_, body_[i], offset_[i], J_);
    }
    A_.middleRows<3>(6 * i) = J_.topRows<3>();
    A_.middleRows<3>(6 * i + 3).noalias() =
        inv_right_jacobian(e_.segment<3>(6 * i + 3)) * J_.bottomRows<3>();
  }
}

double IkSolver::error_norm() const { return e_.norm(); }

void IkSolver::step(int stage, RobotPose* pose) {
  linearise();
  // Weighted rows of this stage (rows with weight 0 are left out: they add nothing).
  int rows = 0;
  double mu = 0;
  for (int i = 0; i < nt_; ++i) {
    const double w[2] = {wp_[i][stage], wr_[i][stage]};
    for (int h = 0; h < 2; ++h) {
      if (w[h] == 0) continue;
      const int r0 = 6 * i + 3 * h;
      WA_.middleRows<3>(rows) = w[h] * A_.middleRows<3>(r0);
      We_.segment<3>(rows) = w[h] * e_.segment<3>(r0);
      mu += We_.segment<3>(rows).squaredNorm();
      rows += 3;
    }
  }
  mu *= s_.lm_damping;
  H_.setZero();
  H_.selfadjointView<Eigen::Lower>().rankUpdate(WA_.topRows(rows).transpose());
  H_.diagonal().array() += mu + s_.damping;
  g_.noalias() = WA_.topRows(rows).transpose() * We_.head(rows);
  const double inf = std::numeric_limits<double>::infinity();
  lo_.head<6>().setConstant(-inf);
  hi_.head<6>().setConstant(inf);
  const double vmax = s_.velocity_limit > 0 ? s_.velocity_limit * s_.velocity_dt : inf;
  for (int j = 0; j < nq_; ++j) {
    const double qj = pose->q[j];
    double lo = s_.limit_gain * (lo_q_[j] - qj), hi = s_.limit_gain * (hi_q_[j] - qj);
    lo = std::max(lo, -vmax);
    hi = std::min(hi, vmax);
    if (lo > hi) lo = hi = 0.5 * (lo + hi);
    lo_[6 + j] = lo;
    hi_[6 + j] = hi;
  }
  dq_.setZero();
  if (qp_.solve(H_, g_, lo_, hi_, &dq_) < 0) {
    throw std::runtime_error("retarget: IK normal matrix not positive definite (non-finite targets?)");
  }
  robot::integrate(model_, dq_, 1.0, &pose->base_pos, &pose->base_quat, &pose->q);
  // The box keeps q inside by construction; this only removes rounding (q + 0.95 (lo - q)
  // can land an ulp past lo when q sits on the limit).
  for (int j = 0; j < nq_; ++j) pose->q[j] = std::min(std::max(pose->q[j], lo_q_[j]), hi_q_[j]);
}

void IkSolver::solve(const TargetFrame& targets, RobotPose* pose, IkFrameStats* stats) {
  if (static_cast<int>(targets.pos.size()) != nt_ || pose->q.size() != nq_) {
    throw std::invalid_argument("IkSolver::solve: targets or pose sized for another config or robot");
  }
  int solves = 0;
  evaluate(targets, *pose);
  for (int stage = 0; stage < 2; ++stage) {
    double cur = error_norm();
    step(stage, pose);
    ++solves;
    evaluate(targets, *pose);
    double next = error_norm();
    int extra = 0;
    while (cur - next > s_.stop_tolerance && extra < s_.max_extra_solves) {
      cur = next;
      step(stage, pose);
      ++solves;
      evaluate(targets, *pose);
      next = error_norm();
      ++extra;
    }
  }
  if (stats) {
    stats->solves = solves;
    stats->pos_error.resize(nt_);
    stats->rot_error.resize(nt_);
    for (int i = 0; i < nt_; ++i) {
      stats->pos_error[i] = e_.segment<3>(6 * i).norm();
      stats->rot_error[i] = e_.segment<3>(6 * i + 3).norm();
    }
  }
}

}  // namespace sh::retarget
