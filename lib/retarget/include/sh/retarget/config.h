// The retargeting config: GMR's SMPL-X -> robot match tables (two IK stages), scales and
// offsets, the solver settings, and this toolkit's post-processing (50 Hz, smoothing, floor,
// velocity clamp, transitions). The default is config/smplx_to_g1.json, compiled into the
// library; a file given by the user is merged over it (objects recursively, lists replaced).
// See docs/retargeting.md for every key and for the GMR quirks decided here.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sh/motion/types.h"
#include "sh/robot/model.h"

namespace sh::retarget {

using motion::Quat;

// One robot body <- one human joint.
struct MatchEntry {
  std::string robot_body;
  std::string human_joint;
  int human = -1;                         // SMPL-X joint index
  std::array<double, 2> pos_weight{};     // per stage
  std::array<double, 2> rot_weight{};
  Eigen::Vector3d pos_offset = Eigen::Vector3d::Zero();  // in the offset target frame
  Quat rot_offset = Quat(1, 0, 0, 0);                    // unit, w x y z, on the right
  double scale = 1.0;                     // GMR scale table entry (before the height ratio)
};

// A frame fixed to a robot body, standing in for a body the model lacks.
struct RobotFrameDef {
  std::string name;
  std::string parent;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // in the parent body's frame
};

struct IkSettings {
  double damping = 0.5;        // global Tikhonov term on the step
  double lm_damping = 1.0;     // per task: mu_t = lm_damping * |W_t e_t|^2
  double limit_gain = 0.95;    // step box: gain * (limit - q)
  double stop_tolerance = 1e-3;
  int max_extra_solves = 10;   // GMR: <= 1 + 10 solves per stage
  double velocity_limit = 0.0; // rad/s per solve over velocity_dt; 0 = off (GMR's effective default)
  double velocity_dt = 0.002;
  bool first_frame_base_at_target = true;  // "target": seed the first frame's base at the pelvis target
  bool initial_qpos_gmr = false;           // "robot_initial_qpos" instead of all-zero joints
};

enum class Smoothing { kNone, kGaussian, kEma };

struct OutputSettings {
  double fps = 50.0;
  Smoothing smoothing = Smoothing::kGaussian;
  double sigma_frames = 1.5;   // gaussian
  int radius_frames = 4;       // gaussian look-ahead (latency) in output frames
  double ema_alpha = 0.5;      // ema: y = alpha x + (1 - alpha) y_prev
  bool floor = true;
  bool floor_per_frame = true;  // "per_frame": every frame's lowest foot point on the floor;
                                // "first_frame": one shift from the first frame (+ a guard)
  std::vector<std::string> feet;  // bodies whose lowest geometry point rests on the floor
  double floor_clearance = 0.0;
  bool velocity_clamp = true;
  double velocity_fraction = 1.0;  // of each joint's hardware velocity limit
  bool transitions = true;
  double transition_in_s = 0.5;
  double transition_out_s = 1.0;
};

struct RetargetConfig {
  nlohmann::json json;  // the resolved document (written beside outputs)
  std::string robot = "g1";
  std::string robot_root = "pelvis";
  std::string human_root = "pelvis";
  double ground_height = 0.0;
  double human_height_assumption = 1.8;
  double height_base = 1.66;      // GMR: h = 1.66 + 0.1 * betas[0]
  double height_per_beta0 = 0.1;
  double height_override = 0.0;   // > 0: use this height instead of the betas heuristic
  bool face_x = true;             // Y-up facing +Z -> Z-up facing +X (else plain Rx(+90))
  // input_frame.canonicalize: per response (one Retargeter, i.e. one clip or one stream from
  // its first push() to finish()), turn the human motion about the vertical so that the
  // first frame's pelvis heading faces +X and shift it so that the first frame's pelvis is at
  // the horizontal origin, before scaling and IK (the paper's "canonicalized by aligning its
  // initial heading and horizontal origin"). Height untouched. See human.h.
  bool canonicalize = true;
  std::vector<MatchEntry> match;
  std::vector<RobotFrameDef> robot_frames;
  IkSettings ik;
  // Per joint name: [lower, upper] for the IK (intersected with the model's limits).
  std::vector<std::pair<std::string, std::array<double, 2>>> ik_joint_limits;
  std::vector<std::pair<std::string, double>> robot_initial_qpos;
  // output.standing_pose: "g1_default" (robot::g1_default_pose, the controller's default_q;
  // standing_pose_g1_default true, standing_pose empty) or explicit joint angles (joints not
  // named are 0).
  bool standing_pose_g1_default = true;
  std::vector<std::pair<std::string, double>> standing_pose;
  OutputSettings output;
};

// The compiled-in default document (config/smplx_to_g1.json).
const nlohmann::json& default_config_json();
// Parses and validates a document; sh::Error("<where>: <key>: <problem>").
RetargetConfig parse_config(const nlohmann::json& doc, const std::string& where = "<config>");
// Default, then `file` (if non-empty; JSON or YAML via sh::io::read_config) merged over it,
// then "--set key=value" overrides.
RetargetConfig load_config(const std::filesystem::path& file = {},
                           const std::vector<std::string>& overrides = {});

// Where a named robot body or frame sits: the body index and a point offset in its frame.
// A body of that name wins; else a config robot_frames entry; else body = -1.
struct BodyPoint {
  int body = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};
BodyPoint resolve_body(const robot::RobotModel& model, const RetargetConfig& config, const std::string& name);

// The human height the scale table is multiplied by (h / human_height_assumption).
double human_height(const RetargetConfig& config, const Eigen::VectorXd& betas);

// The fallback standing pose's joint angles in the model's joint order, as the config gives
// them (before the Retargeter clamps them into the IK limits): robot::g1_default_pose(model)
// for "g1_default", else the named angles with every other joint 0. sh::Error naming the
// joint if the model lacks a named joint (or, for "g1_default", has a joint the G1 has not).
Eigen::VectorXd standing_joints(const robot::RobotModel& model, const RetargetConfig& config);

}  // namespace sh::retarget
