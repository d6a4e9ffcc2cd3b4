// A learned tracking policy exported to ONNX, run on the CPU with OpenCV's dnn module.
//
// One network maps a flat float32 observation (1 x 1574) to 29 actions in IsaacLab order
// (q_cmd = q_default + scale * a, g1_gains.h). The observation concatenates SONIC's mode-0
// ("g1") encoder inputs and its decoder's proprioceptive history (robot-side.md 3.2), every
// joint vector in IsaacLab order, every multi-frame term frame-major (frame 0's values first):
//
//   offset  size  term
//        0     4  encoder_mode_4: one-hot (1, 0, 0, 0) = mode 0
//        4   290  motion_joint_positions_10frame_step5: reference angles, 10 future frames
//                 0.1 s apart (absolute, rad)
//      294   290  motion_joint_velocities_10frame_step5 (rad/s)
//      584    60  motion_anchor_orientation_10frame_step5: per frame the first two columns of
//                 R(q_base^-1 * q_delta * q_ref_root), row-wise (r00 r01 r10 r11 r20 r21);
//                 q_delta aligns the reference heading with the robot's at the first tick
//      644    30  his_base_angular_velocity_10frame_step1: pelvis gyro, last 10 ticks
//      674   290  his_body_joint_positions_10frame_step1: q - q_default
//      964   290  his_body_joint_velocities_10frame_step1: dq
//     1254   290  his_last_actions_10frame_step1
//     1544    30  his_gravity_dir_10frame_step1: R(imu_quat)^T (0, 0, -1)
//   = 1574
// History terms run oldest first, newest (this tick) last; before the first tick they hold
// the first observation. The 10 future frames come from ReferenceQueue with window_step 5.
// SONIC's released encoder / decoder pair (64-d token in between) is not this format; a net
// distilled or trained to this layout is.
#pragma once

#include <deque>
#include <filesystem>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/robot/model.h"

namespace sh::control {

inline constexpr int kPolicyFrames = 10;
inline constexpr int kPolicyWindowStep = 5;
inline constexpr int kPolicyObsSize = 1574;
inline constexpr int kPolicyActions = 29;

// Builds the observation; kept separate from the network so the layout can be tested alone.
class PolicyObservation {
 public:
  PolicyObservation(const robot::RobotModel& model, const JointGains& gains);
  void reset();
  // Requires refs.window.size() == 10; `last_action_isaaclab` is the previous tick's output.
  Eigen::VectorXf build(const sim::LowState& state, const QueueOutput& refs,
                        const Eigen::VectorXd& last_action_isaaclab);

 private:
  const robot::RobotModel& model_;
  JointGains gains_;
  std::deque<Eigen::VectorXd> hist_w_, hist_q_, hist_dq_, hist_a_, hist_g_;
  bool have_delta_ = false;
  Eigen::Vector4d q_delta_ = Eigen::Vector4d(1, 0, 0, 0);
};

class OnnxPolicy : public Controller {
 public:
  // Loads the network and checks it maps 1 x 1574 to 29 values; sh::Error naming the file
  // otherwise.
  OnnxPolicy(const std::filesystem::path& onnx, const robot::RobotModel& model, const JointGains& gains);
  ~OnnxPolicy() override;
  std::string name() const override { return "onnx"; }
  Eigen::VectorXd act(const sim::LowState& state, const QueueOutput& refs) override;  // hardware order
  void reset() override;

  // The raw network output (IsaacLab order) for an observation.
  Eigen::VectorXf forward(const Eigen::VectorXf& obs);
  const Eigen::VectorXf& last_observation() const { return last_obs_; }

 private:
  struct Net;
  std::unique_ptr<Net> net_;
  std::string path_;
  const robot::RobotModel& model_;
  JointGains gains_;
  PolicyObservation obs_;
  Eigen::VectorXd last_action_il_;
  Eigen::VectorXf last_obs_;
};

}  // namespace sh::control
