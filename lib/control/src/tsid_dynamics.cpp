// The whole-body tracker's rigid-body dynamics (tsid_dynamics.h).
#include "tsid_dynamics.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "sh/sim/mjcf.h"

namespace sh::control {

TsidDynamics::TsidDynamics(const robot::RobotModel& model) {
  sim::MjcfOptions o;
  o.floor = false;
  m = sim::load_mjcf_text(sim::mjcf_from_model(model, o), model.name + " (whole-body tracker's model)");
  d = mj_makeData(m);
  n = model.nq();
  nv = m->nv;
  if (m->nq != 7 + n || nv != 6 + n) throw std::invalid_argument("whole-body tracker: expected a floating base");
  for (int j = 0; j < n; ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, model.joints[j].name.c_str());
    dof.push_back(m->jnt_dofadr[id]);
    qadr.push_back(m->jnt_qposadr[id]);
  }
  for (int i = 0; i < 2; ++i) {
    foot[i] = mj_name2id(m, mjOBJ_BODY, robot::kG1FootBodies[i]);
    if (foot[i] < 0)
      throw std::invalid_argument(std::string("whole-body tracker: the model has no body '") + robot::kG1FootBodies[i] + "'");
  }
  pelvis = 1;  // the root body (MuJoCo body 0 is the world)
  effort.resize(n);
  for (int j = 0; j < n; ++j) effort[j] = model.joints[j].effort_limit;
  total_mass = mj_getTotalmass(m);
  qpos.resize(m->nq);
  qvel.resize(nv);
  h.resize(nv);
  M.resize(nv, nv);
  Jc.resize(3 * kFootPoints, nv);
  Jfoot.resize(12, nv);
  Jcom.resize(3, nv);
  Jpel.resize(6, nv);
  jp.resize(3, nv);
  jr.resize(3, nv);
}

TsidDynamics::~TsidDynamics() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
}

Eigen::Vector3d TsidDynamics::com() const { return Eigen::Map<const Eigen::Vector3d>(d->subtree_com + 3 * pelvis); }

void TsidDynamics::set_state(const Eigen::VectorXd& pos) {
  std::copy(pos.data(), pos.data() + m->nq, d->qpos);
  std::copy(qvel.data(), qvel.data() + nv, d->qvel);
  mj_kinematics(m, d);
  mj_comPos(m, d);
}

Eigen::Matrix3d TsidDynamics::body_rot(int b) const { return Eigen::Map<const RowMatrix>(d->xmat + 9 * b, 3, 3); }
Eigen::Vector3d TsidDynamics::point(int b, const Eigen::Vector3d& local) const {
  return Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * b) + body_rot(b) * local;
}

// Position (and rotation) Jacobian rows of a point on body b into J starting at row r.
void TsidDynamics::point_jacobian(int b, const Eigen::Vector3d& local, Eigen::MatrixXd& J, int r, bool rotation) {
  const Eigen::Vector3d p = point(b, local);
  mj_jac(m, d, jp.data(), jr.data(), p.data(), b);
  J.middleRows(r, 3) = jp;
  if (rotation) J.middleRows(r + 3, 3) = jr;
}

// The task Jacobians at the current mjData state: feet (6 rows each), CoM, pelvis (6).
void TsidDynamics::task_jacobians() {
  for (int i = 0; i < 2; ++i) point_jacobian(foot[i], robot::kG1SoleCentre, Jfoot, 6 * i, true);
  mj_jacSubtreeCom(m, d, jp.data(), pelvis);
  Jcom = jp;
  point_jacobian(pelvis, Eigen::Vector3d::Zero(), Jpel, 0, true);
}


// Base position and velocity from the planted feet: soles at the floor, their midpoint at the
// origin, their mean velocity zero. Then the dynamics and every Jacobian at that state.
void TsidDynamics::evaluate(const robot::LowState& s, const bool planted_feet[2]) {
  qpos.setZero();
  qpos.segment<4>(3) = s.imu_quat.normalized();
  qvel.setZero();
  qvel.segment<3>(3) = s.imu_gyro;
  for (int j = 0; j < n; ++j) {
    qpos[qadr[j]] = s.q[j];
    qvel[dof[j]] = s.dq[j];
  }
  set_state(qpos);
  task_jacobians();
  // The base's linear-velocity columns of a point Jacobian are the identity (world frame).
  Eigen::Vector3d mid = Eigen::Vector3d::Zero(), vmid = Eigen::Vector3d::Zero();
  int planted = 0;
  for (int i = 0; i < 2; ++i) {
    if (!planted_feet[i]) continue;
    mid += point(foot[i], robot::kG1SoleCentre);
    vmid += Jfoot.middleRows(6 * i, 3) * qvel;
    ++planted;
  }
  mid /= planted;
  vmid /= planted;
  qpos.head<3>() = -mid;
  qvel.head<3>() = -vmid;
  // J-dot times v by a forward difference along the motion.
  constexpr double kStep = 1e-4;
  Eigen::VectorXd ahead = qpos;
  mj_integratePos(m, ahead.data(), qvel.data(), kStep);
  set_state(ahead);
  task_jacobians();
  dJv_foot = Jfoot * qvel;
  dJv_com = Jcom * qvel;
  dJv_pel = Jpel * qvel;
  set_state(qpos);
  task_jacobians();
  dJv_foot = (dJv_foot - Jfoot * qvel) / kStep;
  dJv_com = (dJv_com - Jcom * qvel) / kStep;
  dJv_pel = (dJv_pel - Jpel * qvel) / kStep;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < kPointsPerFoot; ++k) point_jacobian(foot[i], robot::kG1FootContacts[k], Jc, 3 * (kPointsPerFoot * i + k), false);
  mj_crb(m, d);
  std::vector<double> dense(nv * nv);
  mj_fullM(m, dense.data(), d->qM);
  M = Eigen::Map<RowMatrix>(dense.data(), nv, nv);
  mj_comVel(m, d);
  mj_rne(m, d, 0, h.data());
  for (int k = 0; k < nv; ++k) h[k] += m->dof_damping[k] * qvel[k];  // passive damping
}

}  // namespace sh::control
