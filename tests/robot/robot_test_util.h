// Helpers for the robot tests: random configurations, the official G1 files, and MuJoCo 2.2.2
// as the reference (the official MJCF adapted by adapt_mjcf_for_mujoco222, loaded from a VFS).
#pragma once

#include <mujoco/mujoco.h>

#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"

namespace sh::robot::testing {

inline constexpr const char* kG1Xml = "robots/unitree_g1/g1_29dof_rev_1_0.xml";
inline constexpr const char* kG1Urdf = "robots/unitree_g1/g1_29dof_rev_1_0.urdf";

struct Config {
  Eigen::Vector3d base_pos;
  Quat base_quat;        // unit
  Eigen::VectorXd q;     // within the limits
};

// Random base pose (position in a 2 m box, uniform rotation) and joints uniform in their limits
// (unlimited joints in [-pi, pi]).
Config random_config(const RobotModel& model, std::mt19937* rng);

// MuJoCo model + data, freed on destruction.
struct MujocoModel {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  ~MujocoModel();
};

// Loads MJCF text through MuJoCo's VFS under `vfs_name`. Throws std::runtime_error with
// MuJoCo's message if it fails.
std::unique_ptr<MujocoModel> load_mujoco_text(const std::string& text, const std::string& vfs_name);

// MuJoCo at the configuration of `cfg` for the joints of `model` (matched by name; joints of
// the MuJoCo model that `model` lacks stay at 0): runs mj_kinematics + mj_comPos.
void mujoco_set(const RobotModel& model, const Config& cfg, MujocoModel* mj);

// Column k of our Jacobian -> MuJoCo dof index (base 0-5 to the free joint's dofs, hinges by name).
std::vector<int> dof_map(const RobotModel& model, const MujocoModel& mj);

// Max |a - b| of our 6 x nv (or 3 x nv) block against MuJoCo's row-major 3 x nv arrays.
double jac_error(const Eigen::Ref<const Eigen::MatrixXd>& ours, const std::vector<int>& cols,
                 const double* mj_jac3, int mj_nv);

}  // namespace sh::robot::testing
