// Every writer period of a deploy, for replay and for looking at afterwards: the newest state
// when the command was sent (the 50 Hz controller computed it from one up to 20 ms older) and the
// command, as an npz (docs/deploy.md lists its arrays).
//
//   time_s (T,)            since the writer started (host clock); float64, as state_tick
//   phase (T,)             Phase as an integer (deploy.h order: 0 wait_state ... 6 done)
//   state_tick (T,)        LowState_.tick [ms];  state_age_s (T,): from its host receive time
//   state_q, state_dq, state_tau (T,n);  imu_quat (T,4) w x y z;  imu_gyro (T,3)
//   cmd_q, cmd_dq, cmd_kp, cmd_kd, cmd_tau (T,n);  arm_weight (T,);  sent (T,) 1 = written
//   ref_q, ref_dq (T,n), ref_root_pos (T,3), ref_root_rot (T,4): the reference frame the command
//                          tracks (the default pose outside streaming); ref_tick (T,): the
//                          control tick that made the command (-1 outside streaming)
//   stream_tick (K,), stream_time_s (K,), stream_q, stream_dq (K,n), stream_root_pos (K,3),
//   stream_root_rot (K,4): every control tick of the stream phase and the frame it tracked,
//                          logged by the control thread itself (a stalled writer can miss a
//                          20 ms tick that the controller made up for at once)
//   joint_names (n,)
#pragma once

#include <filesystem>
#include <vector>

#include "sh/control/reference.h"
#include "sh/robot/model.h"
#include "sh/robot/robot_io.h"

namespace sh::deploy {

enum class Phase;

class Recorder {
 public:
  explicit Recorder(const robot::RobotModel& model, double reserve_s = 120.0, double hz = 500.0);
  // t: since the writer started; state_age: how old the state was [s].
  void add(double t, double state_age, Phase phase, const robot::LowState& state, const robot::MotorCommand& cmd,
           const control::RefFrame& target, long target_tick, double arm_weight, bool sent);
  // From the control thread, once per control tick of the stream phase whose command was kept.
  // Touches only its own arrays: safe beside add() on the writer thread.
  void add_stream_tick(long tick, double t, const control::RefFrame& target);
  long size() const { return static_cast<long>(time_.size()); }
  // Atomic (temporary name, then renamed).
  void write(const std::filesystem::path& path) const;

 private:
  std::vector<std::string> names_;
  int n_;
  std::vector<double> time_, tick_, ref_tick_;
  std::vector<float> phase_, age_, weight_, sent_;
  std::vector<float> q_, dq_, tau_, quat_, gyro_, cq_, cdq_, ckp_, ckd_, ctau_, rq_, rdq_, rpos_, rrot_;
  std::vector<double> stream_tick_, stream_time_;
  std::vector<float> sq_, sdq_, spos_, srot_;
};

// A recording read back: every period's command and measured q at the writer's rate, and for a
// replay the references it streamed, at the control rate (the stream_* arrays).
struct Recording {
  std::vector<std::string> joint_names;
  std::vector<double> time_s;
  std::vector<int> phase;
  std::vector<robot::MotorCommand> commands;
  std::vector<Eigen::VectorXd> state_q;
  control::ReferenceMotion references;  // 50 Hz, the stream phase only
};
// sh::Error "<file>: <problem>"; the model's joint names must match the recording's, in order.
Recording read_recording(const std::filesystem::path& path);

}  // namespace sh::deploy
