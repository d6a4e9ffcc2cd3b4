#include "robot_test_util.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace sh::robot::testing {

Config random_config(const RobotModel& model, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  Config c;
  c.base_pos = Eigen::Vector3d(u(*rng), u(*rng), 1.0 + u(*rng));
  Quat q;
  do {
    q = Quat(n(*rng), n(*rng), n(*rng), n(*rng));
  } while (q.norm() < 1e-3);
  c.base_quat = q.normalized();
  c.q.resize(model.nq());
  for (int j = 0; j < model.nq(); ++j) {
    const Joint& jt = model.joints[j];
    const double lo = std::isfinite(jt.lower) ? jt.lower : -M_PI;
    const double hi = std::isfinite(jt.upper) ? jt.upper : M_PI;
    std::uniform_real_distribution<double> uj(lo, hi);
    c.q[j] = uj(*rng);
  }
  return c;
}

MujocoModel::~MujocoModel() {
  if (d) mj_deleteData(d);
  if (m) mj_deleteModel(m);
}

std::unique_ptr<MujocoModel> load_mujoco_text(const std::string& text,
                                              const std::string& vfs_name) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB of fixed arrays: not on the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), vfs_name.c_str(), static_cast<int>(text.size())) != 0) {
    throw std::runtime_error("mj_makeEmptyFileVFS failed");
  }
  const int i = mj_findFileVFS(vfs.get(), vfs_name.c_str());
  std::memcpy(vfs->filedata[i], text.data(), text.size());
  char err[1000] = "";
  auto out = std::make_unique<MujocoModel>();
  out->m = mj_loadXML(vfs_name.c_str(), vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (!out->m) throw std::runtime_error(std::string("MuJoCo: ") + err);
  out->d = mj_makeData(out->m);
  return out;
}

void mujoco_set(const RobotModel& model, const Config& cfg, MujocoModel* mj) {
  mjModel* m = mj->m;
  mjData* d = mj->d;
  mj_resetData(m, d);
  int free_adr = -1;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE) free_adr = m->jnt_qposadr[j];
  }
  if (free_adr < 0) throw std::runtime_error("MuJoCo model has no free joint");
  for (int k = 0; k < 3; ++k) d->qpos[free_adr + k] = cfg.base_pos[k];
  for (int k = 0; k < 4; ++k) d->qpos[free_adr + 3 + k] = cfg.base_quat[k];
  for (int j = 0; j < model.nq(); ++j) {
    const int id = mj_name2id(m, mjOBJ_JOINT, model.joints[j].name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo model lacks joint " + model.joints[j].name);
    d->qpos[m->jnt_qposadr[id]] = cfg.q[j];
  }
  mj_kinematics(m, d);
  mj_comPos(m, d);
}

std::vector<int> dof_map(const RobotModel& model, const MujocoModel& mj) {
  std::vector<int> cols(model.nv(), -1);
  for (int j = 0; j < mj.m->njnt; ++j) {
    if (mj.m->jnt_type[j] == mjJNT_FREE) {
      for (int k = 0; k < 6; ++k) cols[k] = mj.m->jnt_dofadr[j] + k;
    }
  }
  for (int j = 0; j < model.nq(); ++j) {
    const int id = mj_name2id(mj.m, mjOBJ_JOINT, model.joints[j].name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo model lacks joint " + model.joints[j].name);
    cols[6 + j] = mj.m->jnt_dofadr[id];
  }
  return cols;
}

double jac_error(const Eigen::Ref<const Eigen::MatrixXd>& ours, const std::vector<int>& cols,
                 const double* mj_jac3, int mj_nv) {
  double e = 0;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < static_cast<int>(cols.size()); ++c) {
      e = std::max(e, std::abs(ours(r, c) - mj_jac3[r * mj_nv + cols[c]]));
    }
  }
  return e;
}

}  // namespace sh::robot::testing
