// What the G1 reports and accepts, as plain structs: the subset of unitree_hg LowState_ /
// LowCmd_ (robot-side.md 4.1) a whole-body controller reads and writes. Both the simulator and
// a real-robot bridge speak these, so the controller never knows which one it runs on.
//
// Joint vectors are in hardware (DDS motor index) order, 29 entries for the G1.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace sh::sim {

// LowState: joint encoders and the pelvis IMU, published at 500 Hz by the robot.
struct LowState {
  double time = 0.0;      // robot clock [s] when the state was sampled
  uint32_t tick = 0;      // milliseconds, as LowState_.tick
  Eigen::VectorXd q;      // joint positions [rad]
  Eigen::VectorXd dq;     // joint velocities [rad/s]
  Eigen::Vector4d imu_quat = Eigen::Vector4d(1, 0, 0, 0);  // pelvis IMU orientation, w x y z
  Eigen::Vector3d imu_gyro = Eigen::Vector3d::Zero();      // pelvis angular velocity, IMU frame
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

}  // namespace sh::sim
