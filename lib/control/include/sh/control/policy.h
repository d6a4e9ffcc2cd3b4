// SONIC's released tracking policy (nvidia/GEAR-SONIC: model_encoder.onnx, model_decoder.onnx)
// run on the CPU with OpenCV's dnn module, with SONIC's input layout (robot-side.md 3.2).
//
// Every 50 Hz tick:
//   encoder: 1 x 1762 float32 (kSonicEncoderTerms)            -> 64-d token
//   decoder: 1 x 994  float32 (token, then kSonicDecoderTerms) -> 29 actions, IsaacLab order
// and q_cmd = q_default + scale * a in hardware order (g1_gains.h).
//
// The two tables below are the layout: terms in input order, each with its width and whether
// mode 0 ("g1": joint-space reference) fills it. Offsets follow from them (sonic_offset(),
// sonic_layout_table() prints them); the encoder's input is SONIC's superset of every mode's
// terms, and mode 0 leaves the terms it does not use exactly zero. Term semantics:
//   encoder_mode_4: [mode_id, 0, 0, 0], i.e. [0, 0, 0, 0] for mode 0 (not a one-hot).
//   motion_joint_positions_10frame_step5: the reference angles (absolute, rad) of 10 future
//       frames 5 ticks (0.1 s) apart, ReferenceQueue's window with window_step 5.
//   motion_joint_velocities_10frame_step5: their joint velocities (rad/s).
//   motion_anchor_orientation_10frame_step5: per frame the first two columns of
//       R(q_base^-1 * q_delta * q_ref_root), row-wise (r00 r01 r10 r11 r20 r21), q_base the
//       pelvis IMU quaternion; q_delta = heading(q_base) * heading(q_ref_root)^-1 at the first
//       tick after reset() aligns the reference's heading with the robot's.
//   his_base_angular_velocity_10frame_step1: the pelvis gyro of the last 10 ticks.
//   his_body_joint_positions_10frame_step1: q - q_default.
//   his_body_joint_velocities_10frame_step1: dq (raw).
//   his_last_actions_10frame_step1: the policy's actions (raw, IsaacLab order); the newest is
//       the previous tick's.
//   his_gravity_dir_10frame_step1: R(q_base)^T (0, 0, -1).
// Joint vectors are in IsaacLab order, multi-frame terms frame-major (frame 0's values first),
// history terms oldest first and newest (this tick) last; before the first tick every history
// slot holds the first observation.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/robot/model.h"

namespace sh::control {

inline constexpr int kPolicyFrames = 10;      // future frames and history ticks
inline constexpr int kPolicyWindowStep = 5;   // ReferenceQueue window_step for the policy
inline constexpr int kPolicyActions = 29;
inline constexpr int kSonicTokenSize = 64;
inline constexpr int kSonicEncoderMode = 0;   // the only mode built: "g1", joint-space reference

struct PolicyTerm {
  const char* name;
  int width;
  bool mode0;  // filled in mode 0; zero otherwise
};

// Encoder input, in order (release policy/release/observation_config.yaml).
inline constexpr PolicyTerm kSonicEncoderTerms[] = {
    {"encoder_mode_4", 4, true},
    {"motion_joint_positions_10frame_step5", 290, true},
    {"motion_joint_velocities_10frame_step5", 290, true},
    {"motion_root_z_position_10frame_step5", 10, false},
    {"motion_root_z_position", 1, false},
    {"motion_anchor_orientation", 6, false},
    {"motion_anchor_orientation_10frame_step5", 60, true},
    {"motion_lowerbody_joint_positions_10frame_step5", 120, false},
    {"motion_lowerbody_joint_velocities_10frame_step5", 120, false},
    {"vr_3point_local_target", 9, false},
    {"vr_3point_local_orn_target", 12, false},
    {"smpl_joints_10frame_step1", 720, false},
    {"smpl_anchor_orientation_10frame_step1", 60, false},
    {"motion_joint_positions_wrists_10frame_step1", 60, false},
};

// Decoder input, in order.
inline constexpr PolicyTerm kSonicDecoderTerms[] = {
    {"token_state", kSonicTokenSize, true},
    {"his_base_angular_velocity_10frame_step1", 30, true},
    {"his_body_joint_positions_10frame_step1", 290, true},
    {"his_body_joint_velocities_10frame_step1", 290, true},
    {"his_last_actions_10frame_step1", 290, true},
    {"his_gravity_dir_10frame_step1", 30, true},
};

template <std::size_t N>
constexpr int sonic_width(const PolicyTerm (&terms)[N]) {
  int w = 0;
  for (const PolicyTerm& t : terms) w += t.width;
  return w;
}

inline constexpr int kSonicEncoderInput = sonic_width(kSonicEncoderTerms);
inline constexpr int kSonicDecoderInput = sonic_width(kSonicDecoderTerms);
static_assert(kSonicEncoderInput == 1762, "SONIC's encoder takes 1 x 1762");
static_assert(kSonicDecoderInput == 994, "SONIC's decoder takes 1 x 994");

// Offset of the term called `name` in `terms`; -1 when there is none.
template <std::size_t N>
constexpr int sonic_offset(const PolicyTerm (&terms)[N], std::string_view name) {
  int o = 0;
  for (const PolicyTerm& t : terms) {
    if (name == t.name) return o;
    o += t.width;
  }
  return -1;
}

// Both tables as a Markdown table (input, offset, width, term, mode 0), for the docs.
std::string sonic_layout_table();

// Builds both inputs; kept separate from the networks so the layout can be tested alone.
class SonicObservation {
 public:
  SonicObservation(const robot::RobotModel& model, const JointGains& gains);
  void reset();
  // One tick: requires refs.window.size() == 10; `last_action_isaaclab` is the previous tick's
  // output (zeros at the first tick). Advances the history.
  void update(const robot::LowState& state, const QueueOutput& refs, const Eigen::VectorXd& last_action_isaaclab);
  // The last update()'s inputs (std::logic_error before the first update()).
  const Eigen::VectorXf& encoder_input() const;                      // 1762
  Eigen::VectorXf decoder_input(const Eigen::VectorXf& token) const;  // 994; token: 64

 private:
  const robot::RobotModel& model_;
  JointGains gains_;
  std::vector<Eigen::VectorXd> hist_w_, hist_q_, hist_dq_, hist_a_, hist_g_;  // oldest first
  bool have_delta_ = false;
  Eigen::Vector4d q_delta_ = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::VectorXf encoder_in_;
  Eigen::VectorXf history_;  // the decoder input after the token
};

// The Hugging Face nvidia/GEAR-SONIC layout: a folder holding model_encoder.onnx and
// model_decoder.onnx. sh::Error naming the folder and what is missing otherwise.
struct SonicPolicyFiles {
  std::filesystem::path encoder, decoder;
};
SonicPolicyFiles sonic_policy_files(const std::filesystem::path& folder);

class SonicPolicy : public Controller {
 public:
  // Loads both networks and runs each once on zeros: sh::Error naming the file when it cannot
  // be read or its input / output widths are not 1762 -> 64 (encoder) and 994 -> 29 (decoder).
  SonicPolicy(const std::filesystem::path& encoder_onnx, const std::filesystem::path& decoder_onnx,
              const robot::RobotModel& model, const JointGains& gains);
  // A folder in the GEAR-SONIC layout (sonic_policy_files).
  SonicPolicy(const std::filesystem::path& folder, const robot::RobotModel& model, const JointGains& gains);
  SonicPolicy(const SonicPolicyFiles& files, const robot::RobotModel& model, const JointGains& gains);
  ~SonicPolicy() override;
  std::string name() const override { return "sonic"; }
  Eigen::VectorXd act(const robot::LowState& state, const QueueOutput& refs) override;  // hardware order
  void reset() override;

  // The raw networks: 1762 -> 64 and 994 -> 29 (IsaacLab order).
  Eigen::VectorXf encode(const Eigen::VectorXf& encoder_input);
  Eigen::VectorXf decode(const Eigen::VectorXf& decoder_input);

  // The last act()'s inputs and token.
  const SonicObservation& observation() const { return obs_; }
  const Eigen::VectorXf& last_token() const { return token_; }

 private:
  struct Net;
  std::unique_ptr<Net> encoder_, decoder_;
  const robot::RobotModel& model_;
  SonicObservation obs_;
  Eigen::VectorXd last_action_il_;
  Eigen::VectorXf token_;
};

// The former single-network runner's name, kept only so `--controller onnx:FOLDER` in
// tools/sim compiles unchanged; remove once the tool names SonicPolicy.

}  // namespace sh::control
