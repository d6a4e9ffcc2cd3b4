// The built-in whole-body controller (wbc.h explains the law).
#include "sh/control/wbc.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "sh/robot/g1.h"

namespace sh::control {
namespace {
const Eigen::Vector3d kGravity(0, 0, -9.81);
}

WholeBodyController::WholeBodyController(const robot::RobotModel& model, const JointGains& gains, WbcOptions options)
    : model_(model), gains_(gains), options_(options), data_(robot::make_data(model)) {
  for (int i = 0; i < 2; ++i) {
    const char* name = robot::kG1FootBodies[i];
    foot_[i] = model.body_index(name);
    if (foot_[i] < 0) throw std::invalid_argument(std::string("model has no body '") + name + "'");
    for (int b = foot_[i]; b > 0; b = model.bodies[b].parent)
      if (model.bodies[b].joint >= 0) leg_joints_[i].push_back(model.bodies[b].joint);
  }
  sole_offset_ = robot::kG1SoleCentre;  // between the heel and toe contact points, at the sole
  sub_mass_.resize(model.nbody());
  sub_mom_.resize(model.nbody());
  jac_.resize(6, model.nv());
  jac_com_.resize(3, model.nv());
  jac_foot_[0].resize(6, model.nv());
  jac_foot_[1].resize(6, model.nv());
}

Eigen::VectorXd WholeBodyController::act(const robot::LowState& s, const QueueOutput& refs) {
  const int n = model_.nq();
  if (s.q.size() != n || s.dq.size() != n) throw std::invalid_argument("WholeBodyController: state has the wrong size");
  if (refs.window.empty()) throw std::invalid_argument("WholeBodyController: empty reference window");
  robot::forward_kinematics(model_, Eigen::Vector3d::Zero(), s.imu_quat, s.q, &data_);

  // Subtree masses and first moments (parents precede children).
  for (int b = 0; b < model_.nbody(); ++b) {
    const robot::Body& body = model_.bodies[b];
    sub_mass_[b] = body.mass;
    sub_mom_[b] = body.mass * (data_.xpos[b] + data_.xmat[b] * body.com);
  }
  for (int b = model_.nbody() - 1; b > 0; --b) {
    const int p = model_.bodies[b].parent;
    sub_mass_[p] += sub_mass_[b];
    sub_mom_[p] += sub_mom_[b];
  }
  const double M = sub_mass_[0];
  const Eigen::Vector3d com = sub_mom_[0] / M;

  // Velocity: base linear velocity unknown but it cancels in CoM-relative-to-feet terms.
  Eigen::VectorXd qvel = Eigen::VectorXd::Zero(model_.nv());
  qvel.segment<3>(3) = s.imu_gyro;
  qvel.tail(n) = s.dq;
  jac_com_.setZero();
  for (int b = 0; b < model_.nbody(); ++b) {
    const robot::Body& body = model_.bodies[b];
    if (body.mass <= 0) continue;
    robot::frame_jacobian(model_, data_, b, body.com, jac_);
    jac_com_ += body.mass * jac_.topRows(3);
  }
  jac_com_ /= M;
  Eigen::Vector3d p[2];
  for (int i = 0; i < 2; ++i) {
    robot::frame_jacobian(model_, data_, foot_[i], sole_offset_, jac_foot_[i]);
    p[i] = data_.xpos[foot_[i]] + data_.xmat[foot_[i]] * sole_offset_;
  }
  const Eigen::Vector3d mid = 0.5 * (p[0] + p[1]);
  const Eigen::Vector3d v_rel = jac_com_ * qvel - 0.5 * (jac_foot_[0].topRows(3) + jac_foot_[1].topRows(3)) * qvel;
  const Eigen::Vector2d e = com.head<2>() - mid.head<2>() - options_.com_offset;
  const Eigen::Vector2d a_des = -options_.com_kp * e - options_.com_kd * v_rel.head<2>();
  diag_.com_error = e;
  diag_.com_vel = v_rel.head<2>();

  // Desired centre of pressure (linear inverted pendulum: a = g / h (c - p_cop)), then its
  // split: the weight share between the feet puts it on the line between the soles, the rest
  // is a CoP shift inside each sole (limited to the sole).
  const double h = std::max(0.3, com.z() - mid.z());
  const Eigen::Vector2d cop = com.head<2>() - (h / 9.81) * a_des;
  const Eigen::Vector2d d = (p[0] - p[1]).head<2>();
  const double share_left =
      std::clamp(0.5 + (cop - mid.head<2>()).dot(d) / std::max(1e-6, d.squaredNorm()), 0.02, 0.98);
  diag_.left_share = share_left;
  const Eigen::Vector2d base = share_left * p[0].head<2>() + (1 - share_left) * p[1].head<2>();
  Eigen::Vector2d shift = cop - base;
  shift.x() = std::clamp(shift.x(), -0.07, 0.07);
  shift.y() = std::clamp(shift.y(), -0.025, 0.025);
  const Eigen::Vector3d delta(shift.x(), shift.y(), 0.0);
  // The weight, carried at the chosen CoPs; the horizontal balance force is left to the CoP
  // shift (ankle strategy): realised through the hips it would pitch the trunk instead.
  const Eigen::Vector3d F = -M * kGravity + options_.horizontal_force * M * Eigen::Vector3d(a_des.x(), a_des.y(), 0);
  const Eigen::Matrix3d R = data_.xmat[0];
  Eigen::Vector3d m_upright = options_.upright_kp * R.col(2).cross(Eigen::Vector3d::UnitZ()) -
                              options_.upright_kd * (R * s.imu_gyro);
  m_upright.z() = 0;

  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  auto hold = [&](int j) {  // torque holding joint j's distal subtree against gravity
    const int b = model_.joints[j].body;
    const Eigen::Vector3d& o = data_.xanchor[j];
    return -data_.xaxis[j].dot((sub_mom_[b] - sub_mass_[b] * o).cross(kGravity));
  };
  for (int i = 0; i < 2; ++i) {
    const double share = i == 0 ? share_left : 1 - share_left;
    const Eigen::Vector3d f = share * F;
    const Eigen::Vector3d m = delta.cross(f) + share * m_upright;  // about the sole centre
    for (int j : leg_joints_[i]) {
      const Eigen::Vector3d& a = data_.xaxis[j];
      const Eigen::Vector3d& o = data_.xanchor[j];
      tau[j] = hold(j) - a.dot((p[i] - o).cross(f)) - a.dot(m);
    }
  }

  // Targets.
  const RefFrame& r0 = refs.window[0];
  const RefFrame& r1 = refs.window[std::min<std::size_t>(1, refs.window.size() - 1)];
  const double w = std::clamp(options_.lead_s * options_.reference_fps, 0.0, 1.0);
  Eigen::VectorXd q_cmd = gains_.default_q;
  for (int j = 0; j < n; ++j) {
    if (gains_.group[j] == JointGroup::kLegs) {
      // The balance law's own request saturates at the joint range (reference-driven targets
      // below are not clamped here: a reference far out of range is for the monitor to catch).
      const robot::Joint& jt = model_.joints[j];
      q_cmd[j] = std::clamp(q_cmd[j] + tau[j] / gains_.kp[j], jt.lower, jt.upper);
      continue;
    }
    double qr = (1 - w) * r0.q[j] + w * r1.q[j];
    const double dqr = (1 - w) * r0.dq[j] + w * r1.dq[j];
    if (gains_.group[j] == JointGroup::kWaist)
      qr = std::clamp(qr, -options_.waist_limit_rad, options_.waist_limit_rad);
    double t = 0;
    if (options_.gravity_ff) t += hold(j);
    if (options_.velocity_ff) t += gains_.kd[j] * dqr;
    q_cmd[j] = qr + t / gains_.kp[j];
  }
  return command_to_action(gains_, q_cmd);
}

}  // namespace sh::control
