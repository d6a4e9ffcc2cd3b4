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

// 2.2.2 has no load-from-string: the text goes through a virtual file system.
mjModel* load_text(const std::string& text, const std::string& what) {
  auto vfs = std::make_unique<mjVFS>();  // ~ 2 MB of fixed arrays: never on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "sh_sim_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(text.size())) != 0)
    throw sh::Error(what, "cannot place the model text in MuJoCo's VFS");
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], text.data(), text.size());
  char err[1000] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!m) throw sh::Error(what, std::string("MuJoCo 2.2.2 rejects the model: ") + err);
  return m;
}

robot::RobotModel load_robot_model(const SimOptions& o) {
  if (o.model == "g1" || o.model == "unitree_g1" || o.model == "g1_29dof") return robot::g1_model();
  robot::RobotModel m = robot::load_mjcf(o.model);
  // The official MJCF carries no armature; take the motor-class values of the built-in G1.
  const robot::RobotModel& g1 = robot::g1_model();
  for (robot::Joint& j : m.joints) {
    const int k = g1.joint_index(j.name);
    if (j.armature <= 0 && k >= 0) j.armature = g1.joints[k].armature;
    if (!std::isfinite(j.effort_limit) && k >= 0) j.effort_limit = g1.joints[k].effort_limit;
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

}  // namespace

Simulator::Simulator(const SimOptions& options) : options_(options) {
  if (options.physics_substeps < 1) throw std::invalid_argument("physics_substeps must be >= 1");
  if (!(options.mjcf.timestep > 0 && options.mjcf.timestep <= 0.01))
    throw std::invalid_argument("timestep must be in (0, 0.01] s");
  robot_ = load_robot_model(options);
  const bool builtin = robot_.source == "built-in";
  const std::string text = builtin ? mjcf_from_model(robot_, options.mjcf) : adapt_official_mjcf(options.model, options.mjcf);
  m_ = load_text(text, builtin ? std::string("built-in g1") : options.model);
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
  imu_site_ = mj_name2id(m_, mjOBJ_SITE, "imu_in_pelvis");
  tau_ = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(n);
  reset(q0);
}

Simulator::~Simulator() {
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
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
  }
}

LowState Simulator::state() const {
  const int n = robot_.nq();
  LowState s;
  s.time = d_->time;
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
  return s;
}

Truth Simulator::truth() const {
  Truth t;
  t.base_pos = Eigen::Vector3d(d_->qpos[0], d_->qpos[1], d_->qpos[2]);
  t.base_quat = motion::Quat(d_->qpos[3], d_->qpos[4], d_->qpos[5], d_->qpos[6]);
  t.com = Eigen::Vector3d(d_->subtree_com[3], d_->subtree_com[4], d_->subtree_com[5]);
  t.tau = tau_;
  t.contacts = d_->ncon;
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
