// The online retargeter: SMPL-X frames in (any chunking), G1 references at 50 Hz out.
// One Retargeter is one response (a clip, or one generated reply streamed in chunks): its
// first push() starts it, finish() ends it with the transition back to the standing pose.
//
//   canonicalisation (input_frame.canonicalize, default on): the response's first frame fixes
//      a yaw about the vertical and a horizontal shift of the human motion, so that frame's
//      pelvis is at the horizontal origin facing +X (human.h step 2b); every later frame of
//      the response gets the same transform
//   -> human FK + targets (human.h) -> IK per input frame, warm-started (ik.h)
//   -> resample to output.fps (lerp root position and joints, slerp root rotation)
//   -> smoothing: "gaussian" (centred, fixed look-ahead of radius_frames output frames; the
//      ends repeat the first / last frame), "ema" (causal), or "none"
//   -> floor: a height shift that puts the lowest point of the feet' collision geometry on the
//      floor; taken from the first frame here, then (mode "per_frame", the default) again for
//      every frame after the velocity clamp, so one foot always rests on the floor
//   -> transitions: the first in_s seconds blend from the fallback standing pose into the
//      motion; finish() appends out_s seconds back to it (smoothstep weights)
//   -> velocity clamp: each joint's step limited to fraction * its hardware velocity limit
//   -> floor per frame (or, in mode "first_frame", only a guard lifting a frame whose feet
//      would be below the floor); root z only, the joints are not touched
//   -> joint velocities by central differences (one-sided at the ends).
// Every stage keeps its state between push() calls and decides by frame index only, so any
// chunking gives the same frames, bit for bit, as one push() of the whole clip. While
// streaming, the output stops radius + 1 frames short of the last 50 Hz frame the input
// allows (smoothing look-ahead, central difference); finish() flushes them.
#pragma once

#include <deque>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "sh/body/model.h"
#include "sh/retarget/config.h"
#include "sh/retarget/human.h"
#include "sh/retarget/ik.h"
#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"

namespace sh::retarget {

struct RobotFrame {
  Eigen::Vector3d root_pos = Eigen::Vector3d::Zero();
  Quat root_rot = Quat(1, 0, 0, 0);  // w x y z, w >= 0
  Eigen::VectorXd dof_pos;           // hardware order
  Eigen::VectorXd dof_vel;
};

struct RobotMotion {
  double fps = 50.0;
  std::vector<RobotFrame> frames;
  int size() const { return static_cast<int>(frames.size()); }
  motion::RowMatrixXd root_pos() const;  // T x 3
  motion::RowMatrixXd root_rot() const;  // T x 4 (w x y z)
  motion::RowMatrixXd dof_pos() const;   // T x nq
  motion::RowMatrixXd dof_vel() const;
};

struct IkRecord {
  RobotPose pose;      // at the input rate, straight from the IK
  IkFrameStats stats;
};

// Lowest world z of the collision geometry of `bodies` (their origins if they have none),
// after forward_kinematics.
double lowest_point(const robot::RobotModel& model, const robot::RobotData& data,
                    const std::vector<int>& bodies);

class Retargeter {
 public:
  // betas: the clip's shape (used for the skeleton and the height ratio).
  Retargeter(const robot::RobotModel& model, const body::BodyModel& body, const Eigen::VectorXd& betas,
             const RetargetConfig& config, double input_fps);

  // poses: n x 165 axis-angle, trans: n x 3 (SMPL-X world, metres). Appends the output frames
  // that are complete. Throws std::invalid_argument for wrong shapes or non-finite values
  // (nothing of the chunk is used then) or after finish().
  void push(const motion::RowMatrixXd& poses, const motion::RowMatrixXd& trans, RobotMotion* out);
  // Flushes the look-ahead and appends the transition back to the standing pose.
  void finish(RobotMotion* out);

  const std::vector<IkRecord>& ik_records() const { return ik_records_; }
  void set_keep_ik_records(bool keep) { keep_ik_ = keep; }

  // The fallback standing pose under a reference frame: its heading and ground position, the
  // config's standing joints (standing_joints(), clamped into the IK limits), feet on the floor.
  RobotFrame standing_pose(const RobotFrame& reference);
  // The standing joints that standing_pose() uses.
  const Eigen::VectorXd& standing_joints() const { return stand_q_; }

  const HumanTargets& human() const { return human_; }
  const IkSolver& ik() const { return ik_; }
  const std::vector<int>& feet() const { return feet_; }
  int frames_in() const { return n_in_; }
  double output_fps() const { return out_fps_; }
  // Output frames of delay between input and output while streaming (including the up to one
  // frame the resampler waits for the next input frame).
  int latency_frames() const;

 private:
  void resample_push(const RobotPose& pose, RobotMotion* out);
  void smooth_push(const RobotFrame& f, RobotMotion* out);
  void smooth_emit(int m, RobotMotion* out);
  void post_push(RobotFrame f, RobotMotion* out);   // floor, transition in
  void final_push(RobotFrame f, RobotMotion* out);  // clamp, guard, velocity
  void velocity_emit(RobotMotion* out, bool last);
  double lowest_foot(const RobotFrame& f);

  const robot::RobotModel& model_;
  RetargetConfig config_;
  HumanTargets human_;
  IkSolver ik_;
  robot::RobotData data_;
  std::vector<int> feet_;
  Eigen::VectorXd vel_limit_;  // per joint, rad/s (inf when unknown)
  Eigen::VectorXd stand_q_;    // standing joints, clamped into the IK limits
  double in_fps_, out_fps_;
  bool finished_ = false;
  bool keep_ik_ = true;
  // IK
  int n_in_ = 0;
  RobotPose pose_;
  TargetFrame targets_;
  IkFrameStats stats_;
  std::vector<IkRecord> ik_records_;
  // resampling
  RobotPose prev_in_;
  long long k_out_ = 0;
  // smoothing
  std::vector<double> weights_;
  std::deque<RobotFrame> sbuf_;
  long long sbuf_base_ = 0, s_received_ = 0, s_emitted_ = 0;
  RobotFrame ema_;
  // post
  long long n_post_ = 0;
  double floor_offset_ = 0;
  RobotFrame stand_in_, last_post_;
  int n_trans_in_ = 0;
  // final
  bool have_final_ = false;
  Eigen::VectorXd q_prev_;
  std::deque<RobotFrame> vbuf_;
  long long n_final_ = 0;
};

// A whole clip at once (chunk <= 0) or in chunks of `chunk` input frames, through one
// Retargeter; the same result either way.
struct ClipResult {
  RobotMotion motion;
  std::vector<IkRecord> ik;
  double human_height = 0, scale_ratio = 0;
  double seconds = 0;  // wall time of the retargeting
};
ClipResult retarget_clip(const robot::RobotModel& model, const body::BodyModel& body,
                         const Eigen::VectorXd& betas, const motion::RowMatrixXd& poses,
                         const motion::RowMatrixXd& trans, double fps, const RetargetConfig& config,
                         int chunk = 0, const std::function<void(int)>& progress = {});

}  // namespace sh::retarget
