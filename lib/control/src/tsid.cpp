// The whole-body tracker (tsid.h explains the problem it solves each tick).
#include "sh/control/tsid.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "sh/control/qp.h"
#include "sh/motion/rotation.h"
#include "sh/robot/kinematics.h"
#include "tsid_dynamics.h"

namespace sh::control {
namespace {

constexpr int kPoints = kFootPoints;
constexpr double kGravity = 9.81;

Eigen::Matrix3d rot_z(double a) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R(0, 0) = R(1, 1) = std::cos(a);
  R(1, 0) = std::sin(a);
  R(0, 1) = -R(1, 0);
  return R;
}

// Heading of the feet: the direction of the sum of both feet's forward (x) axes.
double feet_heading(const Eigen::Matrix3d& left, const Eigen::Matrix3d& right) {
  const Eigen::Vector3d x = left.col(0) + right.col(0);
  return std::atan2(x.y(), x.x());
}

// Where the reference puts the pelvis and the CoM relative to its own feet (midpoint of the
// soles, axes along their heading).
struct RelativePose {
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero(), com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d pelvis_rot = Eigen::Matrix3d::Identity();
};

}  // namespace

struct TsidController::Impl {
  const robot::RobotModel& model;
  TsidDynamics dyn;
  int n = 0, nv = 0, nx = 0;
  // Reference FK (lib/robot).
  robot::RobotData ref_data;
  int ref_foot[2] = {-1, -1};
  robot::MotorCommand last;
  bool have_last = false;
  std::vector<int> leg_side;  // per joint: 0 left leg, 1 right leg, -1 neither
  // A recovery step in progress (positions relative to the stance sole, world-aligned axes).
  struct Step {
    bool active = false;
    int swing = -1;
    double t = 0, duration = 0;
    Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();
    Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
    double rest_until = -1;  // no new step before this time on `clock`
  } step;
  double clock = 0;  // control ticks / fps since reset
  bool stance(int i) const { return !step.active || step.swing != i; }

  Impl(const robot::RobotModel& robot_model, const JointGains& g) : model(robot_model), dyn(robot_model) {
    n = dyn.n;
    nv = dyn.nv;
    nx = nv + 3 * kPoints;
    for (int i = 0; i < 2; ++i) {
      ref_foot[i] = model.body_index(robot::kG1FootBodies[i]);
      if (ref_foot[i] < 0)
        throw std::invalid_argument(std::string("whole-body tracker: the model has no body '") + robot::kG1FootBodies[i] + "'");
    }
    ref_data = robot::make_data(model);
    for (int j = 0; j < n; ++j) {
      const std::string& name = model.joints[j].name;
      leg_side.push_back(g.group[j] != JointGroup::kLegs ? -1 : name.rfind("left_", 0) == 0 ? 0 : 1);
    }
  }
  void estimate_and_evaluate(const robot::LowState& s) {
    const bool planted[2] = {stance(0), stance(1)};
    dyn.evaluate(s, planted);
  }

  // The box around the planted feet's contact points, in the heading frame Rh.
  void support_box(const Eigen::Matrix3d& Rh, Eigen::Vector2d* lo, Eigen::Vector2d* hi) const {
    *lo = Eigen::Vector2d::Constant(1e9);
    *hi = Eigen::Vector2d::Constant(-1e9);
    for (int i = 0; i < 2; ++i) {
      if (!stance(i)) continue;
      for (int k = 0; k < kPointsPerFoot; ++k) {
        const Eigen::Vector2d c = (Rh.transpose() * dyn.point(dyn.foot[i], robot::kG1FootContacts[k])).head<2>();
        *lo = lo->cwiseMin(c);
        *hi = hi->cwiseMax(c);
      }
    }
  }

  // The capture point xi = c + c'/w (horizontal, the estimate's frame) and the linear inverted
  // pendulum's natural frequency w = sqrt(g / c_z).
  Eigen::Vector2d capture_point(double* omega0) const {
    const Eigen::Vector3d com = dyn.com();
    *omega0 = std::sqrt(kGravity / std::max(0.3, com.z()));
    const Eigen::Vector3d com_vel = dyn.Jcom * dyn.qvel;
    return com.head<2>() + com_vel.head<2>() / *omega0;
  }

  // A recovery step when the capture point has left the feet: the foot on the side it left by
  // (or the less loaded one for a push straight ahead or back) goes to where the capture point
  // will be at touchdown, plus an overshoot, within the leg's reach.
  bool maybe_start_step(const TsidOptions& o, const Eigen::VectorXd& forces) {
    const Eigen::Matrix3d Rh = rot_z(feet_heading(dyn.body_rot(dyn.foot[0]), dyn.body_rot(dyn.foot[1])));
    Eigen::Vector2d lo, hi;
    support_box(Rh, &lo, &hi);
    double w0 = 0;
    Eigen::Vector3d xi = Eigen::Vector3d::Zero();
    xi.head<2>() = capture_point(&w0);
    const Eigen::Vector2d xh = (Rh.transpose() * xi).head<2>();
    const Eigen::Vector2d outside = (xh - hi).cwiseMax(0.0) + (lo - xh).cwiseMax(0.0);
    if (outside.norm() < o.step_trigger_m) return false;
    double load[2] = {0, 0};
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < kPointsPerFoot; ++k) load[i] += forces[3 * (kPointsPerFoot * i + k) + 2];
    const int swing = xh.y() > hi.y() ? 0 : xh.y() < lo.y() ? 1 : load[0] <= load[1] ? 0 : 1;
    const int st = 1 - swing;
    const Eigen::Vector3d p_st = dyn.point(dyn.foot[st], robot::kG1SoleCentre), p_sw = dyn.point(dyn.foot[swing], robot::kG1SoleCentre);
    Eigen::Vector3d at_touchdown = p_st + (xi - p_st) * std::exp(w0 * o.step_duration_s);
    at_touchdown.z() = p_st.z();
    const Eigen::Vector3d rel = Rh.transpose() * (at_touchdown - p_st), now = Rh.transpose() * (p_sw - p_st);
    const double side = swing == 0 ? 1.0 : -1.0;
    const double dx = std::clamp(rel.x() + std::copysign(o.step_overshoot_m, rel.x()), -o.max_step_m, o.max_step_m);
    const double dy = side * std::clamp(std::max(side * now.y(), side * rel.y() + o.step_overshoot_m), o.min_step_width_m,
                                        o.max_step_width_m);
    step.active = true;
    step.swing = swing;
    step.t = 0;
    step.duration = o.step_duration_s;
    step.from = p_sw - p_st;
    step.to = Rh * Eigen::Vector3d(dx, dy, 0.0);
    step.to.z() = -o.touchdown_depth_m;
    step.rot = dyn.body_rot(dyn.foot[swing]);
    ++steps;
    return true;
  }
  long steps = 0;

  // The reference's feet, filtered: the frame the reference is carried from onto the robot's
  // feet. A reference step moves it over anchor_tau_s instead of at once, so the pelvis and CoM
  // targets follow weight shifts but not the feet the robot cannot move.
  bool anchored = false;
  Eigen::Vector3d anchor_mid = Eigen::Vector3d::Zero();
  double anchor_heading = 0;

  void reference_fk(const RefFrame& f) {
    robot::forward_kinematics(model, Eigen::Vector3d::Zero(), f.root_rot, f.q, &ref_data);
  }
  // From the frame whose FK is in ref_data.
  void update_anchor(double alpha) {
    const Eigen::Vector3d mid = 0.5 * (ref_data.xpos[ref_foot[0]] + ref_data.xmat[ref_foot[0]] * robot::kG1SoleCentre +
                                       ref_data.xpos[ref_foot[1]] + ref_data.xmat[ref_foot[1]] * robot::kG1SoleCentre);
    const double heading = feet_heading(ref_data.xmat[ref_foot[0]], ref_data.xmat[ref_foot[1]]);
    if (!anchored) {
      anchor_mid = mid;
      anchor_heading = heading;
      anchored = true;
      return;
    }
    // Only the horizontal position and the heading are filtered: the feet's height below the
    // pelvis is the reference's pelvis height.
    anchor_mid.head<2>() += alpha * (mid - anchor_mid).head<2>();
    anchor_mid.z() = mid.z();
    anchor_heading += alpha * std::remainder(heading - anchor_heading, 2 * M_PI);
  }
  // The pose of the frame whose FK is in ref_data, relative to the anchor.
  RelativePose relative_pose() const {
    const Eigen::Matrix3d Rt = rot_z(-anchor_heading);
    RelativePose p;
    p.pelvis = Rt * (ref_data.xpos[0] - anchor_mid);
    p.pelvis_rot = Rt * ref_data.xmat[0];
    p.com = Rt * (robot::center_of_mass(model, ref_data) - anchor_mid);
    return p;
  }

  // This tick's task targets, in the estimate's frame (origin at the planted soles).
  struct Targets {
    RefFrame r0, r1;  // the reference now and one frame on
    double w = 0;     // the look-ahead between them
    Eigen::Matrix3d Rh = Eigen::Matrix3d::Identity();  // the feet's heading
    Eigen::Vector2d lo, hi;                             // the support box in the heading frame
    Eigen::Vector3d com_target, com_vel_ref;
    double height_ref = 0, height_vel_ref = 0;
    Eigen::Matrix3d R_ref;
    Eigen::Vector3d omega_ref;
  };

  Targets targets(const QueueOutput& refs, const TsidOptions& o, TsidDiagnostics* diag) {
    Targets t;
    // The reference a little ahead, its pelvis and CoM carried from its feet onto ours.
    t.r0 = refs.window[0];
    t.r1 = refs.window[std::min<std::size_t>(1, refs.window.size() - 1)];
    t.w = std::clamp(o.lead_s * o.reference_fps, 0.0, 1.0);
    const double w = t.w;
    reference_fk(t.r0);
    update_anchor(std::clamp(1.0 / (o.anchor_tau_s * o.reference_fps), 0.0, 1.0));
    const RelativePose p0 = relative_pose();
    reference_fk(t.r1);
    const RelativePose p1 = relative_pose();
    t.Rh = rot_z(feet_heading(dyn.body_rot(dyn.foot[0]), dyn.body_rot(dyn.foot[1])));
    const Eigen::Matrix3d& Rh = t.Rh;
    const Eigen::Vector3d com_ref = Rh * ((1 - w) * p0.com + w * p1.com);
    t.com_vel_ref = Rh * (p1.com - p0.com) * o.reference_fps;
    t.height_ref = (1 - w) * p0.pelvis.z() + w * p1.pelvis.z();
    t.height_vel_ref = (p1.pelvis.z() - p0.pelvis.z()) * o.reference_fps;
    t.R_ref = Rh * p0.pelvis_rot;
    t.omega_ref = Rh * motion::matrix_to_axis_angle(p1.pelvis_rot * p0.pelvis_rot.transpose()) * o.reference_fps;
    // The CoM target stays inside the planted feet's box, shrunk by the margin.
    support_box(Rh, &t.lo, &t.hi);
    Eigen::Vector3d c = Rh.transpose() * com_ref;
    const Eigen::Vector2d inner_lo = t.lo.array() + o.support_margin, inner_hi = t.hi.array() - o.support_margin;
    for (int k = 0; k < 2; ++k) c[k] = std::clamp(c[k], inner_lo[k], std::max(inner_lo[k], inner_hi[k]));
    diag->com_clamp_m = (c - Rh.transpose() * com_ref).head<2>().norm();
    t.com_target = Rh * c;
    diag->com_reference = com_ref;
    diag->com_target = t.com_target;
    return t;
  }

  // Objective 1/2 x'Hx + g'x from weighted rows  w (A x - b): balance, pelvis, swing foot,
  // joints, regularisers.
  void objective(const Targets& t, const robot::LowState& s, const JointGains& gains, const TsidOptions& o,
                 TsidDiagnostics* diag, QpProblem* qp_out) {
    QpProblem& qp = *qp_out;
    const RefFrame& r0 = t.r0;
    const RefFrame& r1 = t.r1;
    const double w = t.w;
    const Eigen::Matrix3d& Rh = t.Rh;
    const Eigen::Vector2d& lo = t.lo;
    const Eigen::Vector2d& hi = t.hi;
    const Eigen::Vector3d& com_target = t.com_target;
    const Eigen::Vector3d& com_vel_ref = t.com_vel_ref;
    const Eigen::Matrix3d& R_ref = t.R_ref;
    const Eigen::Vector3d& omega_ref = t.omega_ref;
    const double height_ref = t.height_ref, height_vel_ref = t.height_vel_ref;
    const Eigen::Vector3d com = dyn.com();
    const Eigen::Vector3d pel_vel = dyn.Jpel.topRows(3) * dyn.qvel;
    const Eigen::Vector3d omega = dyn.Jpel.bottomRows(3) * dyn.qvel;
    const double height = dyn.qpos[2];
    const Eigen::Matrix3d R = dyn.body_rot(dyn.pelvis);
    diag->com = com;
    auto add_rows = [&](const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double weight) {
      const double w2 = weight * weight;
      qp.H.topLeftCorner(nv, nv).noalias() += w2 * A.transpose() * A;
      qp.g.head(nv).noalias() -= w2 * A.transpose() * b;
    };
    // Balance on the divergent component of motion xi = c + c'/w (capture point): the centre of
    // pressure that brings xi back to its target, clamped into the feet, and the CoM acceleration
    // the linear inverted pendulum gets from it, so the CoM task never asks for more than the
    // feet can push.
    double omega0 = 0;
    const Eigen::Vector2d xi = capture_point(&omega0);
    const bool clamped = diag->com_clamp_m > 1e-9;
    Eigen::Vector2d xi_ref = com_target.head<2>();
    if (!clamped) xi_ref += com_vel_ref.head<2>() / omega0;
    if (step.active) xi_ref = 0.5 * step.to.head<2>();  // towards the middle of the coming support
    Eigen::Vector2d cop = Rh.topLeftCorner<2, 2>().transpose() * (xi + (o.dcm_gain / omega0) * (xi - xi_ref));
    // Past the feet the pendulum alone cannot stop the CoM: the part of the request beyond the
    // support (up to cop_reach) is left to angular momentum (the hip strategy: the QP turns the
    // torso and arms, at the cost of their tasks).
    for (int k = 0; k < 2; ++k) cop[k] = std::clamp(cop[k], lo[k] + o.cop_margin - o.cop_reach, hi[k] - o.cop_margin + o.cop_reach);
    cop = Rh.topLeftCorner<2, 2>() * cop;
    diag->cop = cop;
    const Eigen::Vector2d com_acc = omega0 * omega0 * (com.head<2>() - cop);
    add_rows(dyn.Jcom.topRows(2), com_acc - dyn.dJv_com.head<2>(), o.com_weight);
    const double z_acc = o.height_kp * (height_ref - height) + o.height_kd * (height_vel_ref - pel_vel.z());
    add_rows(dyn.Jpel.row(2), Eigen::VectorXd::Constant(1, z_acc - dyn.dJv_pel[2]), o.height_weight);
    Eigen::Vector3d rot_err = motion::matrix_to_axis_angle(R_ref * R.transpose());
    if (rot_err.norm() > o.max_posture_error) rot_err *= o.max_posture_error / rot_err.norm();
    const Eigen::Vector3d ang_acc = o.orientation_kp * rot_err + o.orientation_kd * (omega_ref - omega);
    add_rows(dyn.Jpel.bottomRows(3), ang_acc - dyn.dJv_pel.tail<3>(), o.orientation_weight);
    if (step.active) {  // the swing foot along a minimum-jerk path with a lift
      const int sw = step.swing;
      const double T = step.duration, x = std::clamp(step.t / T, 0.0, 1.0);
      const double b = x * x * x * (10 - 15 * x + 6 * x * x), db = 30 * x * x * (1 - x) * (1 - x) / T,
                   ddb = 60 * x * (1 - 3 * x + 2 * x * x) / (T * T);
      const Eigen::Vector3d span = step.to - step.from;
      const double hgt = o.step_height_m;
      Eigen::Vector3d p_des = step.from + span * b, v_des = span * db, a_des = span * ddb;
      p_des.z() += 16 * hgt * x * x * (1 - x) * (1 - x);
      v_des.z() += 32 * hgt * x * (1 - x) * (1 - 2 * x) / T;
      a_des.z() += 32 * hgt * (1 - 6 * x + 6 * x * x) / (T * T);
      const Eigen::Vector3d p = dyn.point(dyn.foot[sw], robot::kG1SoleCentre);
      const Eigen::VectorXd v6 = dyn.Jfoot.middleRows(6 * sw, 6) * dyn.qvel;
      Eigen::VectorXd acc6(6);
      acc6.head<3>() = a_des + o.swing_kp * (p_des - p) + o.swing_kd * (v_des - v6.head<3>());
      acc6.tail<3>() = o.swing_kp * motion::matrix_to_axis_angle(step.rot * dyn.body_rot(dyn.foot[sw]).transpose()) -
                       o.swing_kd * v6.tail<3>();
      add_rows(dyn.Jfoot.middleRows(6 * sw, 6), acc6 - dyn.dJv_foot.segment(6 * sw, 6), o.swing_weight);
    }
    for (int j = 0; j < n; ++j) {
      const double q_ref = (1 - w) * r0.q[j] + w * r1.q[j];
      const double dq_ref = (1 - w) * r0.dq[j] + w * r1.dq[j];
      const double ddq_ref = (r1.dq[j] - r0.dq[j]) * o.reference_fps;
      // The error saturates: a reference the feet cannot follow asks for a bounded acceleration.
      const double e = std::clamp(q_ref - s.q[j], -o.max_posture_error, o.max_posture_error);
      const double acc = ddq_ref + o.posture_kp * e + o.posture_kd * (dq_ref - s.dq[j]);
      const JointGroup g = gains.group[j];
      double wj = g == JointGroup::kLegs ? o.leg_weight : g == JointGroup::kWaist ? o.waist_weight : o.arm_weight;
      if (step.active && leg_side[j] == step.swing) wj = o.swing_leg_weight;
      qp.H(dyn.dof[j], dyn.dof[j]) += wj * wj;
      qp.g[dyn.dof[j]] -= wj * wj * acc;
    }
    const double total_mass = dyn.total_mass;
    const double wf2 = o.force_weight * o.force_weight, wa2 = o.acceleration_weight * o.acceleration_weight;
    for (int k = 0; k < kPoints; ++k) {
      for (int c = 0; c < 3; ++c) qp.H(nv + 3 * k + c, nv + 3 * k + c) += wf2;
      qp.g[nv + 3 * k + 2] -= wf2 * total_mass * kGravity / (step.active ? kPointsPerFoot : kPoints);
    }
    qp.H.topLeftCorner(nv, nv).diagonal().array() += wa2;

  }

  // Equalities: the floating base's dynamics, planted feet at rest, a swing foot without forces.
  // Inequalities: friction pyramids with a minimum normal force, torque and joint limits.
  void constraints(const robot::LowState& s, const TsidOptions& o, QpProblem* qp_out) {
    QpProblem& qp = *qp_out;
    const int ne = step.active ? 6 + 6 + 3 * kPointsPerFoot : 18;
    qp.A = Eigen::MatrixXd::Zero(ne, nx);
    qp.b = Eigen::VectorXd::Zero(ne);
    qp.A.topLeftCorner(6, nv) = dyn.M.topRows(6);
    qp.A.topRightCorner(6, 3 * kPoints) = -dyn.Jc.leftCols(6).transpose();
    qp.b.head(6) = -dyn.h.head(6);
    int row = 6;
    for (int i = 0; i < 2; ++i) {
      if (stance(i)) {
        qp.A.block(row, 0, 6, nv) = dyn.Jfoot.middleRows(6 * i, 6);
        qp.b.segment(row, 6) = -dyn.dJv_foot.segment(6 * i, 6) - o.foot_damping * (dyn.Jfoot.middleRows(6 * i, 6) * dyn.qvel);
        row += 6;
      } else {
        for (int c = 0; c < 3 * kPointsPerFoot; ++c) qp.A(row++, nv + 3 * kPointsPerFoot * i + c) = 1;
      }
    }

    // Inequalities: friction pyramids with a minimum normal force; torque limits.
    const int nf = 5 * kPoints;
    qp.C = Eigen::MatrixXd::Zero(nf + 4 * n, nx);
    qp.d = Eigen::VectorXd::Zero(nf + 4 * n);
    for (int k = 0; k < kPoints; ++k) {
      const int c = nv + 3 * k, r = 5 * k;
      if (!stance(k / kPointsPerFoot)) {  // its forces are zero: rows that always hold
        qp.d.segment(r, 5).setConstant(-1);
        continue;
      }
      qp.C(r, c + 2) = 1;
      qp.d[r] = o.min_normal_force;
      for (int a = 0; a < 2; ++a)
        for (int sgn : {-1, 1}) {
          const int row = r + 1 + 2 * a + (sgn > 0);
          qp.C(row, c + 2) = o.friction;
          qp.C(row, c + a) = sgn;
        }
    }
    for (int j = 0; j < n; ++j) {
      const int dj = dyn.dof[j];
      const double lim = std::isfinite(dyn.effort[j]) ? o.torque_margin * dyn.effort[j] : 1e6;
      // tau_j = M_j qdd + h_j - Jc_j' f
      Eigen::RowVectorXd row(nx);
      row.head(nv) = dyn.M.row(dj);
      row.tail(3 * kPoints) = -dyn.Jc.col(dj).transpose();
      qp.C.row(nf + 2 * j) = -row;  // tau_j <= lim
      qp.d[nf + 2 * j] = dyn.h[dj] - lim;
      qp.C.row(nf + 2 * j + 1) = row;  // tau_j >= -lim
      qp.d[nf + 2 * j + 1] = -lim - dyn.h[dj];
    }

    // Joint limits: the position a control period ahead stays in range (mink's configuration
    // limit, in acceleration form); a joint already past its limit may at most stop.
    const double hl = 1.0 / o.reference_fps, h2 = 0.5 * hl * hl;
    for (int j = 0; j < n; ++j) {
      const robot::Joint& jt = model.joints[j];
      if (!jt.limited()) continue;
      const int dj = dyn.dof[j], r = nf + 2 * n + 2 * j;
      const double drift = s.q[j] + s.dq[j] * hl;
      qp.C(r, dj) = h2;  // q + dq h + h2 qdd >= lower
      qp.d[r] = std::min(jt.lower - drift, -s.dq[j] * hl * (s.dq[j] < 0 ? 1.0 : 0.0));
      qp.C(r + 1, dj) = -h2;  // ... <= upper
      qp.d[r + 1] = std::min(drift - jt.upper, s.dq[j] * hl * (s.dq[j] > 0 ? 1.0 : 0.0));
    }

  }
};

TsidController::TsidController(const robot::RobotModel& model, const JointGains& gains, TsidOptions options)
    : impl_(std::make_unique<Impl>(model, gains)), options_(options) {
  diag_.tau = Eigen::VectorXd::Zero(model.nq());
  diag_.forces = Eigen::VectorXd::Zero(3 * kPoints);
}

TsidController::~TsidController() = default;

void TsidController::reset() {
  impl_->have_last = false;
  impl_->step = Impl::Step{};
  impl_->clock = 0;
  impl_->anchored = false;
  diag_.qp_failures = 0;
}

robot::MotorCommand TsidController::command(const robot::LowState& s, const QueueOutput& refs, const JointGains& gains) {
  Impl& I = *impl_;
  const TsidOptions& o = options_;
  const int n = I.n, nv = I.nv, nx = I.nx;
  if (s.q.size() != n || s.dq.size() != n) throw std::invalid_argument("whole-body tracker: state has the wrong size");
  if (refs.window.empty()) throw std::invalid_argument("whole-body tracker: empty reference window");
  I.clock += 1.0 / o.reference_fps;
  if (I.step.active) {
    I.step.t += 1.0 / o.reference_fps;
    if (I.step.t > I.step.duration + 1e-9) {  // touchdown: both feet planted again
      I.step.active = false;
      I.step.rest_until = I.clock + o.step_rest_s;
    }
  }
  I.estimate_and_evaluate(s);
  if (o.recovery_steps && !I.step.active && I.clock >= I.step.rest_until && I.maybe_start_step(o, diag_.forces))
    I.estimate_and_evaluate(s);  // the stance foot alone is the origin now
  diag_.stepping = I.step.active;
  diag_.steps = I.steps;

  QpProblem qp;
  qp.H = Eigen::MatrixXd::Zero(nx, nx);
  qp.g = Eigen::VectorXd::Zero(nx);
  I.objective(I.targets(refs, o, &diag_), s, gains, o, &diag_, &qp);
  I.constraints(s, o, &qp);
  const int nf = 5 * kPoints;
  const auto t0 = std::chrono::steady_clock::now();
  QpResult res = solve_qp(qp);
  if (res.status != QpStatus::kSolved) {  // without the torque and joint limits (the clamps below hold)
    qp.C.conservativeResize(nf, Eigen::NoChange);
    qp.d.conservativeResize(nf);
    res = solve_qp(qp);
  }
  diag_.solve_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  diag_.qp_iterations = res.iterations;
  if (res.status != QpStatus::kSolved) {
    ++diag_.qp_failures;
    if (I.have_last) return I.last;
    return action_to_command(gains, Eigen::VectorXd::Zero(n));  // the default pose
  }

  // The torques as feed-forward; the PD set to where the solution is half a control period on.
  const Eigen::VectorXd qdd = res.x.head(nv), f = res.x.tail(3 * kPoints);
  robot::MotorCommand cmd = robot::MotorCommand::zero(n);
  const double th = o.plan_ahead_s;
  for (int j = 0; j < n; ++j) {
    const int dj = I.dyn.dof[j];
    double tau = I.dyn.M.row(dj).dot(qdd) + I.dyn.h[dj] - I.dyn.Jc.col(dj).dot(f);
    if (std::isfinite(I.dyn.effort[j])) tau = std::clamp(tau, -I.dyn.effort[j], I.dyn.effort[j]);
    diag_.tau[j] = tau;
    cmd.tau[j] = tau;
    const robot::Joint& jt = I.model.joints[j];
    cmd.q[j] = std::clamp(s.q[j] + s.dq[j] * th + 0.5 * qdd[dj] * th * th, jt.lower, jt.upper);
    cmd.dq[j] = s.dq[j] + qdd[dj] * th;
    cmd.kp[j] = gains.kp[j];
    cmd.kd[j] = gains.kd[j];
  }
  diag_.forces = f;
  I.last = cmd;
  I.have_last = true;
  return cmd;
}

}  // namespace sh::control
