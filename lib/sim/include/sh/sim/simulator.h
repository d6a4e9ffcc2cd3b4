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

#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"
#include "sh/robot/model.h"
#include "sh/sim/mjcf.h"
#include "sh/robot/robot_io.h"

struct mjModel_;
struct mjData_;

namespace sh::sim {

// What makes the simulated robot less ideal than a model (all off by default; realistic() turns
// on the values a G1 test bench would use).
struct Realism {
  // Coulomb joint friction (MuJoCo frictionloss) [N m]: unitree_mujoco's and SONIC's sim2sim
  // values are 0.2, and 0.1 on the wrists.
  double joint_friction = 0.0, wrist_friction = 0.0;
  // Feet touch the floor only through the official four 5 mm spheres per foot (the built-in
  // model's fitted foot box, a larger support polygon, stops colliding).
  bool point_feet = false;
  // Pelvis IMU noise, white, per axis: gyroscope [rad/s], orientation [rad], accelerometer
  // [m/s^2]. The official MJCF annotates 5e-4 rad/s and 1e-2 m/s^2; realistic() takes ten
  // times that for the gyro and adds an attitude-filter error.
  double gyro_noise = 0.0, orientation_noise = 0.0, acc_noise = 0.0;
  double latency_s = 0.0;  // sensor-to-command latency: read() returns the state this old
  // Model randomisation: every body's mass and inertia times mass_scale * U(1 - mass_spread,
  // 1 + mass_spread); every geom's sliding friction times friction_scale * U(1 - f, 1 + f).
  double mass_scale = 1.0, mass_spread = 0.0;
  double friction_scale = 1.0, friction_spread = 0.0;
  unsigned seed = 1;  // of the noise and the randomisation
};

struct SimOptions {
  // "g1" (built-in description -> mjcf_from_model) or a path to an MJCF file (the official
  // g1_29dof_rev_1_0.xml; adapted with adapt_official_mjcf). Joints are matched by name.
  std::string model = "g1";
  MjcfOptions mjcf;
  int physics_substeps = 1;  // MuJoCo steps per PD period (period = substeps * timestep)
  Realism realism;

  // The realistic test bench: physics and the motor PD at 1 kHz (as unitree_mujoco's bridge),
  // commands at 500 Hz, joint friction, four-point feet, IMU noise and `latency_s` latency.
  static SimOptions realistic(double latency_s = 0.002, unsigned seed = 1);
};

using robot::LowState;
using robot::MotorCommand;
using robot::Truth;

class Simulator : public robot::RobotIO {
 public:
  explicit Simulator(const SimOptions& options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const robot::RobotModel& robot() const { return robot_; }
  const SimOptions& options() const { return options_; }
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

  // The state the robot publishes now: exact unless realism adds noise or latency.
  LowState state();
  Truth truth() const override;

  // An external force on a body (world frame, at its centre of mass) for `duration` seconds
  // from now; e.g. a push on "torso_link".
  void push(const std::string& body, const Eigen::Vector3d& force, double duration) override;

  // Sets joint j's velocity (hardware order) now: a joint-speed spike for fault injection.
  void kick_joint(int j, double dq) override;

  long nonfinite_commands() const { return nonfinite_; }
  // MuJoCo warnings raised so far (instability, contact buffer full...), summed.
  int mujoco_warnings() const;

  // robot::RobotIO: one command period per write(), state() as the reading.
  const robot::RobotModel& model() const override { return robot_; }
  double period() const override { return pd_period(); }
  double now() const override { return time(); }
  LowState read() override { return state(); }
  void write(const MotorCommand& cmd) override { step(cmd); }
  bool has_truth() const override { return true; }
  void start(const Eigen::VectorXd& q) override { reset(q); }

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
  void apply_realism();
  LowState exact_state() const;
  Eigen::Vector3d imu_velocity() const;
  void update_imu_acc();
  void record_state();           // keeps the states latency_s needs
  std::deque<LowState> delayed_; // oldest first
  int delay_steps_ = 0;          // latency in physics steps
  std::mt19937 rng_;
  Eigen::Vector3d imu_vel_prev_ = Eigen::Vector3d::Zero();  // IMU site velocity, last step (world)
  Eigen::Vector3d imu_acc_ = Eigen::Vector3d::Zero();       // its specific force, IMU frame
};

}  // namespace sh::sim
