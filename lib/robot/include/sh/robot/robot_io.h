// What the G1 reports and accepts, as plain structs, and the interface a closed loop drives.
//
// LowState and MotorCommand are the parts of unitree_hg LowState_ / LowCmd_ (robot-side.md 4.1)
// a whole-body controller and its safety monitor read and write. RobotIO is the one thing the
// closed loop talks to: the simulator implements it over MuJoCo, a DDS bridge over the network,
// so neither the controller nor the loop links MuJoCo or knows which one it runs on.
//
// Joint vectors are in hardware (DDS motor index) order, 29 entries for the G1.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "sh/motion/types.h"
#include "sh/robot/model.h"

namespace sh::robot {

// LowState: joint encoders, motor status and the pelvis IMU, published at 500 Hz by the robot.
struct LowState {
  double time = 0.0;          // robot clock [s] when the state was sampled
  double received = 0.0;      // host clock [s] when it arrived (the simulator: = time)
  uint32_t tick = 0;          // milliseconds, as LowState_.tick
  uint8_t mode_machine = 0;   // G1 variant (5 = g1_29dof_rev_1_0); 0 = not reported
  Eigen::VectorXd q;          // joint positions [rad]
  Eigen::VectorXd dq;         // joint velocities [rad/s]
  Eigen::VectorXd tau_est;    // estimated joint torques [N m] (may be empty)
  Eigen::VectorXd temperature;      // motor temperature [deg C], the hotter sensor (may be empty)
  Eigen::VectorXi motor_error;      // MotorState_.motorstate, 0 = no error (may be empty)
  Eigen::Vector4d imu_quat = Eigen::Vector4d(1, 0, 0, 0);  // pelvis IMU orientation, w x y z
  Eigen::Vector3d imu_gyro = Eigen::Vector3d::Zero();      // pelvis angular velocity, IMU frame
  Eigen::Vector3d imu_acc = Eigen::Vector3d::Zero();       // specific force, IMU frame [m/s^2]
};

// LowCmd: per motor q, dq, kp, kd, tau; the motor driver applies
// tau + kp (q - q_meas) + kd (dq - dq_meas), saturated at the motor's effort limit.
struct MotorCommand {
  Eigen::VectorXd q, dq, kp, kd, tau;

  // Zero gains, zero torque (motors free) for n joints.
  static MotorCommand zero(int n) {
    MotorCommand c;
    c.q = c.dq = c.kp = c.kd = c.tau = Eigen::VectorXd::Zero(n);
    return c;
  }
};

// What only a simulator knows (for reports and fall checks).
struct Truth {
  Eigen::Vector3d base_pos = Eigen::Vector3d::Zero();
  motion::Quat base_quat = motion::Quat(1, 0, 0, 0);
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::VectorXd tau;  // joint torques applied in the last command period (hardware order)
  int contacts = 0;
  long nonfinite_commands = 0;  // command entries that were not finite (applied as zero torque)
  int warnings = 0;             // simulator warnings (instability, full contact buffer...)
};

// The robot as a closed loop sees it: one command per period, the latest state in between.
// A simulator advances its physics by one period in write(); a real robot's writer thread
// paces the period itself.
class RobotIO {
 public:
  virtual ~RobotIO() = default;
  virtual const RobotModel& model() const = 0;
  virtual double period() const = 0;  // command period [s]
  virtual double now() const = 0;     // the clock state ages are measured against [s]
  virtual LowState read() = 0;        // the newest state
  virtual void write(const MotorCommand& cmd) = 0;

  // Test bench only (a simulator); a real robot has none of these.
  virtual bool has_truth() const { return false; }
  virtual Truth truth() const { return {}; }
  // An external force on a body (world frame, at its centre of mass) for `duration` seconds.
  virtual void push(const std::string& body, const Eigen::Vector3d& force, double duration) {
    (void)body, (void)force, (void)duration;
  }
  virtual void kick_joint(int j, double dq) { (void)j, (void)dq; }
  virtual void start(const Eigen::VectorXd& q) { (void)q; }  // standing start at q (simulators)
};

}  // namespace sh::robot
