// The G1 in MuJoCo 2.2.2, stepped one PD period at a time.
#include "sh/sim/simulator.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/motion/rotation.h"
#include "sh/robot/g1.h"
#include "sh/robot/load.h"

namespace sh::sim {
namespace {

robot::RobotModel load_robot_model(const SimOptions& o) {
  if (o.model == "g1" || o.model == "unitree_g1" || o.model == "g1_29dof") return robot::g1_model();
  robot::RobotModel m = robot::load_mjcf(o.model);
  // The official MJCF carries no armature; take the motor-class values of the built-in G1.
  const robot::RobotModel& g1 = robot::g1_model();
  for (robot::Joint& j : m.joints) {
    const int k = g1.joint_index(j.name);
    if (j.armature <= 0 && k >= 0) j.armature = g1.joints[k].armature;
    if (!std::isfinite(j.effort_limit) && k >= 0) j.effort_limit = g1.joints[k].effort_limit;
    // Velocity limits live in the URDF only; the built-in model carries them.
    if (!std::isfinite(j.velocity_limit) && k >= 0) j.velocity_limit = g1.joints[k].velocity_limit;
  }
  return m;
}

// Lowest point of the robot's collision geoms (world z), after mj_forward.
double lowest_point(const mjModel* m, const mjData* d) {
  double low = std::numeric_limits<double>::infinity();
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == 0 || m->geom_contype[g] == 0) continue;
    const double* p = d->geom_xpos + 3 * g;
    const double* R = d->geom_xmat + 9 * g;  // row-major; row 2 = world z of the local axes
    const double* s = m->geom_size + 3 * g;
    switch (m->geom_type[g]) {
      case mjGEOM_SPHERE: low = std::min(low, p[2] - s[0]); break;
      case mjGEOM_CAPSULE: low = std::min(low, p[2] - std::abs(R[8]) * s[1] - s[0]); break;
      case mjGEOM_CYLINDER:
        low = std::min(low, p[2] - std::abs(R[8]) * s[1] - s[0] * std::sqrt(std::max(0.0, 1 - R[8] * R[8])));
        break;
      case mjGEOM_BOX:
        low = std::min(low, p[2] - std::abs(R[6]) * s[0] - std::abs(R[7]) * s[1] - std::abs(R[8]) * s[2]);
        break;
      case mjGEOM_MESH: {
        const int mesh = m->geom_dataid[g];
        const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
        for (int i = 0; i < m->mesh_vertnum[mesh]; ++i)
          low = std::min(low, p[2] + R[6] * v[3 * i] + R[7] * v[3 * i + 1] + R[8] * v[3 * i + 2]);
        break;
      }
      default: low = std::min(low, p[2] - m->geom_rbound[g]);
    }
  }
  return low;
}

bool is_wrist(const std::string& joint) { return joint.find("wrist") != std::string::npos; }

}  // namespace

SimOptions SimOptions::realistic(double latency_s, unsigned seed) {
  SimOptions o;
  o.mjcf.timestep = 0.001;
  o.physics_substeps = 2;
  o.realism.joint_friction = 0.2;
  o.realism.wrist_friction = 0.1;
  o.realism.point_feet = true;
  o.realism.gyro_noise = 5e-3;
  o.realism.orientation_noise = 2e-3;
  o.realism.acc_noise = 1e-2;
  o.realism.latency_s = latency_s;
  o.realism.seed = seed;
  return o;
}

Simulator::Simulator(const SimOptions& options) : options_(options) {
  if (options.physics_substeps < 1) throw std::invalid_argument("physics_substeps must be >= 1");
  if (!(options.mjcf.timestep > 0 && options.mjcf.timestep <= 0.01))
    throw std::invalid_argument("timestep must be in (0, 0.01] s");
  robot_ = load_robot_model(options);
  const bool builtin = robot_.source == "built-in";
  const std::string text = builtin ? mjcf_from_model(robot_, options.mjcf) : adapt_official_mjcf(options.model, options.mjcf);
  m_ = load_mjcf_text(text, builtin ? std::string("built-in g1") : options.model);
  m_->opt.timestep = options.mjcf.timestep;
  m_->opt.integrator = mjINT_EULER;
  d_ = mj_makeData(m_);
  const int n = robot_.nq();
  qpos_adr_.resize(n);
  dof_adr_.resize(n);
  for (int j = 0; j < n; ++j) {
    const int id = mj_name2id(m_, mjOBJ_JOINT, robot_.joints[j].name.c_str());
    if (id < 0 || m_->jnt_type[id] != mjJNT_HINGE)
      throw sh::Error(options.model, "MuJoCo model has no hinge joint '" + robot_.joints[j].name + "'");
    qpos_adr_[j] = m_->jnt_qposadr[id];
    dof_adr_[j] = m_->jnt_dofadr[id];
    // Armature and passive damping set here for both paths (the official file has neither).
    m_->dof_armature[dof_adr_[j]] = robot_.joints[j].armature;
    m_->dof_damping[dof_adr_[j]] = robot_.joints[j].damping + options.mjcf.joint_damping;
    const Realism& r = options.realism;
    m_->dof_frictionloss[dof_adr_[j]] = is_wrist(robot_.joints[j].name) ? r.wrist_friction : r.joint_friction;
  }
  if (m_->nq != 7 + n || m_->jnt_type[0] != mjJNT_FREE)
    throw sh::Error(options.model, "expected a floating base (free joint first) and " + std::to_string(n) + " hinges");
  // Robot geoms touch the floor only (the official file's collision meshes collide with
  // everything by default).
  const int floor = mj_name2id(m_, mjOBJ_GEOM, "sh_floor");
  for (int g = 0; g < m_->ngeom; ++g) {
    if (g == floor) continue;
    if (m_->geom_contype[g] || m_->geom_conaffinity[g]) {
      m_->geom_contype[g] = 1;
      m_->geom_conaffinity[g] = 0;
    }
  }
  apply_realism();
  imu_site_ = mj_name2id(m_, mjOBJ_SITE, "imu_in_pelvis");
  tau_ = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(n);
  reset(q0);
}

Simulator::~Simulator() {
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void Simulator::apply_realism() {
  const Realism& r = options_.realism;
  if (!(r.joint_friction >= 0 && r.wrist_friction >= 0)) throw std::invalid_argument("joint friction must be >= 0");
  if (!(r.gyro_noise >= 0 && r.orientation_noise >= 0 && r.acc_noise >= 0))
    throw std::invalid_argument("IMU noise must be >= 0");
  if (!(r.latency_s >= 0 && r.latency_s <= 0.1)) throw std::invalid_argument("latency must be in [0, 0.1] s");
  if (!(r.mass_scale > 0 && r.mass_spread >= 0 && r.mass_spread < 1))
    throw std::invalid_argument("mass_scale must be > 0 and mass_spread in [0, 1)");
  if (!(r.friction_scale > 0 && r.friction_spread >= 0 && r.friction_spread < 1))
    throw std::invalid_argument("friction_scale must be > 0 and friction_spread in [0, 1)");
  rng_.seed(r.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int b = 1; b < m_->nbody; ++b) {
    const double s = r.mass_scale * (1 + r.mass_spread * unit(rng_));
    m_->body_mass[b] *= s;
    for (int k = 0; k < 3; ++k) m_->body_inertia[3 * b + k] *= s;
  }
  const int floor = mj_name2id(m_, mjOBJ_GEOM, "sh_floor");
  for (int g = 0; g < m_->ngeom; ++g) m_->geom_friction[3 * g] *= r.friction_scale * (1 + r.friction_spread * unit(rng_));
  if (r.point_feet) {
    // On the ankle-roll links, only the 5 mm contact spheres keep touching the floor.
    int spheres = 0;
    for (int g = 0; g < m_->ngeom; ++g) {
      if (g == floor) continue;
      const char* body = mj_id2name(m_, mjOBJ_BODY, m_->geom_bodyid[g]);
      if (!body || std::string(body).find("ankle_roll_link") == std::string::npos) continue;
      const bool point = m_->geom_type[g] == mjGEOM_SPHERE && m_->geom_size[3 * g] <= 0.006;
      if (point && m_->geom_contype[g]) ++spheres;
      if (!point) m_->geom_contype[g] = m_->geom_conaffinity[g] = 0;
    }
    if (spheres != 8)
      throw sh::Error(options_.model, "point_feet: expected 4 contact spheres per foot, found " + std::to_string(spheres));
  }
  delay_steps_ = static_cast<int>(std::lround(r.latency_s / m_->opt.timestep));
}

double Simulator::pd_period() const { return options_.physics_substeps * m_->opt.timestep; }
double Simulator::time() const { return d_->time; }

void Simulator::reset(const Eigen::VectorXd& q) {
  if (q.size() != robot_.nq()) throw std::invalid_argument("reset: q has the wrong size");
  mj_resetData(m_, d_);
  d_->qpos[0] = d_->qpos[1] = 0;
  d_->qpos[2] = 1.0;
  d_->qpos[3] = 1;
  d_->qpos[4] = d_->qpos[5] = d_->qpos[6] = 0;
  for (int j = 0; j < robot_.nq(); ++j) d_->qpos[qpos_adr_[j]] = q[j];
  mj_forward(m_, d_);
  d_->qpos[2] -= lowest_point(m_, d_) - 0.0005;
  mj_forward(m_, d_);
  push_until_ = -1;
  push_force_.setZero();
  tau_.setZero();
  nonfinite_ = 0;
  delayed_.clear();
  imu_vel_prev_ = imu_velocity();
  imu_acc_ = Eigen::Vector3d::Zero();
  record_state();
}

void Simulator::step(const MotorCommand& cmd) {
  const int n = robot_.nq();
  if (cmd.q.size() != n || cmd.dq.size() != n || cmd.kp.size() != n || cmd.kd.size() != n || cmd.tau.size() != n)
    throw std::invalid_argument("MotorCommand: every field needs " + std::to_string(n) + " entries");
  for (int s = 0; s < options_.physics_substeps; ++s) {
    for (int j = 0; j < n; ++j) {
      const double q = d_->qpos[qpos_adr_[j]], dq = d_->qvel[dof_adr_[j]];
      double tau = cmd.tau[j] + cmd.kp[j] * (cmd.q[j] - q) + cmd.kd[j] * (cmd.dq[j] - dq);
      if (!std::isfinite(tau)) {
        tau = 0;
        ++nonfinite_;
      }
      const double lim = robot_.joints[j].effort_limit;
      if (std::isfinite(lim)) tau = std::clamp(tau, -lim, lim);
      d_->qfrc_applied[dof_adr_[j]] = tau;
      tau_[j] = tau;
    }
    if (push_body_ >= 0) {
      double* f = d_->xfrc_applied + 6 * push_body_;
      const bool on = d_->time < push_until_;
      for (int k = 0; k < 3; ++k) f[k] = on ? push_force_[k] : 0.0;
      if (!on) push_body_ = -1;
    }
    mj_step(m_, d_);
    update_imu_acc();
    record_state();
  }
}

Eigen::Vector3d Simulator::imu_velocity() const {
  if (imu_site_ < 0) return Eigen::Vector3d::Zero();
  double v[6];
  mj_objectVelocity(m_, d_, mjOBJ_SITE, imu_site_, v, 0);  // world frame: (angular, linear)
  return Eigen::Vector3d(v[3], v[4], v[5]);
}

void Simulator::update_imu_acc() {
  // Specific force in the IMU frame from the site's velocity change over one step; mjData's
  // velocities after mj_step belong to the step's start, so this lags by one step (1-2 ms).
  const Eigen::Vector3d v = imu_velocity();
  const Eigen::Vector3d a = (v - imu_vel_prev_) / m_->opt.timestep;
  imu_vel_prev_ = v;
  if (imu_site_ < 0) return;
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = d_->site_xmat[9 * imu_site_ + 3 * r + c];
  imu_acc_ = R.transpose() * (a - Eigen::Vector3d(0, 0, -9.81));
}

void Simulator::record_state() {
  if (delay_steps_ <= 0) return;
  delayed_.push_back(exact_state());
  while (static_cast<int>(delayed_.size()) > delay_steps_ + 1) delayed_.pop_front();
}

LowState Simulator::state() {
  LowState s = delay_steps_ > 0 && !delayed_.empty() ? delayed_.front() : exact_state();
  // The robot's clock stamps the sample; it reaches the controller `latency` later.
  s.received = d_->time;
  const Realism& r = options_.realism;
  if (r.gyro_noise > 0) {
    std::normal_distribution<double> n(0.0, r.gyro_noise);
    for (int k = 0; k < 3; ++k) s.imu_gyro[k] += n(rng_);
  }
  if (r.acc_noise > 0) {
    std::normal_distribution<double> n(0.0, r.acc_noise);
    for (int k = 0; k < 3; ++k) s.imu_acc[k] += n(rng_);
  }
  if (r.orientation_noise > 0) {
    // A small rotation: axis-angle components ~ N(0, sigma).
    std::normal_distribution<double> n(0.0, r.orientation_noise);
    const motion::Quat e = motion::axis_angle_to_quat(Eigen::Vector3d(n(rng_), n(rng_), n(rng_)));
    double out[4];
    mju_mulQuat(out, s.imu_quat.data(), e.data());
    s.imu_quat = Eigen::Vector4d(out[0], out[1], out[2], out[3]).normalized();
    if (s.imu_quat[0] < 0) s.imu_quat = -s.imu_quat;
  }
  return s;
}

LowState Simulator::exact_state() const {
  const int n = robot_.nq();
  LowState s;
  s.time = d_->time;
  s.received = d_->time;
  s.mode_machine = 5;  // the model simulated is g1_29dof_rev_1_0
  s.tick = static_cast<uint32_t>(std::llround(d_->time * 1000.0));
  s.q.resize(n);
  s.dq.resize(n);
  for (int j = 0; j < n; ++j) {
    s.q[j] = d_->qpos[qpos_adr_[j]];
    s.dq[j] = d_->qvel[dof_adr_[j]];
  }
  // The free joint's qpos[3:7] is the pelvis orientation and qvel[3:6] its angular velocity in
  // the pelvis frame: exact for the current state (body kinematics in mjData lag one step
  // after mj_step). The IMU site's fixed rotation in the pelvis is applied on top.
  motion::Quat qb(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
  Eigen::Vector3d w(d_->qvel[3], d_->qvel[4], d_->qvel[5]);
  if (imu_site_ >= 0 && m_->site_bodyid[imu_site_] == 1) {
    const double* sq = m_->site_quat + 4 * imu_site_;
    double out[4];
    mju_mulQuat(out, qb.data(), sq);
    qb = motion::Quat(out[0], out[1], out[2], out[3]);
    w = motion::quat_to_matrix(motion::Quat(sq[0], sq[1], sq[2], sq[3])).transpose() * w;
  }
  if (qb[0] < 0) qb = -qb;
  s.imu_quat = qb.normalized();
  s.imu_gyro = w;
  s.imu_acc = imu_acc_;
  s.tau_est = tau_;
  return s;
}

Truth Simulator::truth() const {
  Truth t;
  t.base_pos = Eigen::Vector3d(d_->qpos[0], d_->qpos[1], d_->qpos[2]);
  t.base_quat = motion::Quat(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
  t.com = Eigen::Vector3d(d_->subtree_com[3], d_->subtree_com[4], d_->subtree_com[5]);
  t.tau = tau_;
  t.contacts = d_->ncon;
  t.nonfinite_commands = nonfinite_;
  t.warnings = mujoco_warnings();
  return t;
}

void Simulator::push(const std::string& body, const Eigen::Vector3d& force, double duration) {
  const int id = mj_name2id(m_, mjOBJ_BODY, body.c_str());
  if (id < 0) throw std::invalid_argument("push: no body '" + body + "'");
  if (push_body_ >= 0 && push_body_ != id) {
    for (int k = 0; k < 6; ++k) d_->xfrc_applied[6 * push_body_ + k] = 0;
  }
  push_body_ = id;
  push_force_ = force;
  push_until_ = d_->time + duration;
}

void Simulator::kick_joint(int j, double dq) {
  if (j < 0 || j >= robot_.nq()) throw std::invalid_argument("kick_joint: no joint " + std::to_string(j));
  d_->qvel[dof_adr_[j]] = dq;
}

int Simulator::mujoco_warnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d_->warning[i].number;
  return n;
}

}  // namespace sh::sim
