// Robot reference motions and the 50 Hz reference queue the controller reads.
//
// File layout (lib/retarget's output, docs/retargeting.md): npz with fps, root_pos (T,3),
// root_rot (T,4) w x y z, dof_pos (T,nq), dof_vel (T,nq) in hardware order, joint_names (nq,).
//
// The queue mirrors how SONIC consumes a stream (robot-side.md 3.2): one frame per 20 ms control
// tick, a sliding window of future frames (10 by default; frames past the end repeat the last),
// chunks appended as the generator delivers them, a jump to the newest chunk when the delay
// (the older frames still queued in front of the newest chunk) grows too large, and smooth
// transitions from the default standing pose into the stream and back when it runs dry.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"
#include "sh/robot/model.h"

namespace sh::control {

struct ReferenceMotion {
  double fps = 50.0;
  motion::RowMatrixXd root_pos;  // (T,3)
  motion::RowMatrixXd root_rot;  // (T,4) w x y z
  motion::RowMatrixXd dof_pos;   // (T,nq) hardware order
  motion::RowMatrixXd dof_vel;   // (T,nq)
  int frames() const { return static_cast<int>(dof_pos.rows()); }
};

// Reads and checks a reference npz for `model`: shapes, finite values, fps > 0, joint names (when
// present) a permutation of the model's (columns are reordered to the model's order). Resampled
// to `fps` (joints linearly, root by lerp / slerp; velocities by central differences) when the
// file's rate differs. Every problem is an sh::Error "<file>: <problem>".
ReferenceMotion read_reference_npz(const std::filesystem::path& path, const robot::RobotModel& model,
                                   double fps = 50.0);
ReferenceMotion resample_reference(const ReferenceMotion& motion, double fps);

// How the reference stands, from FK of every frame (for a model with the G1's ankle-roll links):
// what a controller whose feet stay flat on the floor can and cannot follow.
struct ReferenceStance {
  double foot_tilt_rms_rad = 0, foot_tilt_max_rad = 0;  // each sole's normal against vertical
  double stance_width_min_m = 0, stance_width_max_m = 0;  // horizontal distance of the soles
  double foot_travel_max_m = 0;   // furthest a sole gets from where it was at the first frame
  double foot_moving_share = 0;   // share of frames x feet with a sole faster than 0.15 m/s
};
ReferenceStance reference_stance(const ReferenceMotion& motion, const robot::RobotModel& model);

// One reference sample.
struct RefFrame {
  Eigen::VectorXd q, dq;  // hardware order
  motion::Quat root_rot = motion::Quat(1, 0, 0, 0);
  Eigen::Vector3d root_pos = Eigen::Vector3d::Zero();
};

enum class QueueMode { kIdle, kEntering, kTracking, kLeaving };
const char* mode_name(QueueMode m);

struct QueueOptions {
  double fps = 50.0;          // frames and control ticks per second
  int window = 10;            // future frames handed to the controller
  int window_step = 1;        // ticks between window frames (SONIC's encoder uses 5)
  double max_delay_s = 0.5;   // delay above which the queue jumps to the newest chunk
  double blend_in_s = 1.0;    // default pose -> stream
  double blend_out_s = 1.0;   // stream -> default pose
  double jump_blend_s = 0.2;  // old position -> newest chunk after a jump
};

struct QueueOutput {
  std::vector<RefFrame> window;  // window[0] = the target for this tick
  QueueMode mode = QueueMode::kIdle;
  double backlog_s = 0.0;  // delay: frames queued in front of the newest chunk / fps
  bool jumped = false;     // this tick reset to the newest chunk
};

class ReferenceQueue {
 public:
  ReferenceQueue(Eigen::VectorXd default_q, QueueOptions options = {});

  // Appends a chunk (frames [begin, end) of `motion`, end = -1: to the end) to the stream.
  // Throws std::invalid_argument on a joint-count mismatch.
  void push(const ReferenceMotion& motion, int begin = 0, int end = -1);
  // Appends one frame (e.g. a fault-injection test's corrupted frame).
  void push_frame(const RefFrame& frame);

  // One control tick: consumes a frame and returns the window.
  QueueOutput tick();

  int buffered() const { return static_cast<int>(frames_.size()); }
  QueueMode mode() const { return mode_; }
  long jumps() const { return jumps_; }
  const QueueOptions& options() const { return options_; }

 private:
  struct Stored {
    RefFrame frame;
    bool chunk_start = false;
  };
  RefFrame blended(int k) const;  // output frame k ticks ahead of now (k = 0: this tick)
  RefFrame stream_frame(int k) const;

  Eigen::VectorXd default_q_;
  QueueOptions options_;
  std::deque<Stored> frames_;  // frames_[0] = next frame to play
  QueueMode mode_ = QueueMode::kIdle;
  // Blend from `from_` (a fixed pose) to the target over [blend_t0_, blend_t0_ + blend_len_).
  Eigen::VectorXd from_;
  motion::Quat from_rot_ = motion::Quat(1, 0, 0, 0);  // the pelvis orientation blended from
  long now_ = 0;  // ticks
  long blend_t0_ = 0;
  double blend_len_ = 0;
  RefFrame last_output_;
  RefFrame last_stream_;
  long jumps_ = 0;
};

}  // namespace sh::control
