// The G1 in MuJoCo 2.2.2: one call advances one PD period.
//
// The real G1's motor drivers run the PD law on (q, dq, kp, kd, tau) from LowCmd; the deploy
// stack republishes the latest command at 500 Hz and LowState arrives at 500 Hz (robot-side.md
// 3.2). Simulator mirrors that: step(cmd) computes the joint torques from the command and the
// current joint state (saturated at each motor's effort limit), applies them for
// `physics_substeps` MuJoCo steps, and state() is the LowState the robot would publish.
// With timestep 0.002 and 1 substep the PD loop and the state both run at 500 Hz.
//
// Joint armature (reflected rotor inertia) comes from the robot model (the built-in G1 carries
// SONIC's per-motor values); without it the explicit PD loop on the light ankle and wrist
// links diverges within 50 ms (robot-side.md 2.3).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"
#include "sh/robot/model.h"
#include "sh/sim/mjcf.h"
#include "sh/sim/robot_io.h"

struct mjModel_;
struct mjData_;

namespace sh::sim {

struct SimOptions {
  // "g1" (built-in description -> mjcf_from_model) or a path to an MJCF file (the official
  // g1_29dof_rev_1_0.xml; adapted with adapt_official_mjcf). Joints are matched by name.
  std::string model = "g1";
  MjcfOptions mjcf;
  int physics_substeps = 1;  // MuJoCo steps per PD period (period = substeps * timestep)
};

// Ground truth the robot cannot measure directly (for reports and fall checks).
struct Truth {
  Eigen::Vector3d base_pos = Eigen::Vector3d::Zero();
  motion::Quat base_quat = motion::Quat(1, 0, 0, 0);
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::VectorXd tau;  // joint torques applied in the last PD period (hardware order)
  int contacts = 0;
};

class Simulator {
 public:
  explicit Simulator(const SimOptions& options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const robot::RobotModel& robot() const { return robot_; }
  int num_joints() const { return robot_.nq(); }
  double pd_period() const;  // [s]
  double time() const;

  // Standing start: joints at q (hardware order), zero velocities, base upright at the origin
  // and lowered until the lowest collision geom touches the floor.
  void reset(const Eigen::VectorXd& q);

  // One PD period. Throws std::invalid_argument on a wrong-sized command. Non-finite entries
  // are not filtered here (that is the controller's safety monitor's job) but never reach
  // MuJoCo: a non-finite torque is applied as zero and counted in nonfinite_commands().
  void step(const MotorCommand& cmd);

  LowState state() const;
  Truth truth() const;

  // An external force on a body (world frame, at its centre of mass) for `duration` seconds
  // from now; e.g. a push on "torso_link".
  void push(const std::string& body, const Eigen::Vector3d& force, double duration);

  // Sets joint j's velocity (hardware order) now: a joint-speed spike for fault injection.
  void kick_joint(int j, double dq);

  long nonfinite_commands() const { return nonfinite_; }
  // MuJoCo warnings raised so far (instability, contact buffer full...), summed.
  int mujoco_warnings() const;

  mjModel_* mj_model() const { return m_; }
  mjData_* mj_data() const { return d_; }

 private:
  robot::RobotModel robot_;
  SimOptions options_;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  std::vector<int> qpos_adr_, dof_adr_;  // per hardware joint
  int imu_site_ = -1;
  int push_body_ = -1;
  Eigen::Vector3d push_force_ = Eigen::Vector3d::Zero();
  double push_until_ = -1.0;
  Eigen::VectorXd tau_;
  long nonfinite_ = 0;
};

}  // namespace sh::sim
