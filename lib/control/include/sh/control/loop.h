// The closed loop in simulation: a reference stream -> ReferenceQueue -> controller (50 Hz) ->
// SafetyMonitor -> MotorCommand (500 Hz) -> Simulator, with the measurements the sim tool
// reports and the fault injections the tests use.
//
// Stream model: the clip is delivered in chunks, "just in time" (the next chunk is pushed when
// fewer than stream_lead_s of frames are buffered), as a generator would stream it; repeats
// are separated by gap_s of silence (the queue blends to the default pose and back, as at a
// speech boundary). Tracking errors compare the measured joint angles at each tick with that
// tick's reference target (window[0]) while references are active (not idle) and the robot
// is not in damping; legs are compared with their reference too, although the built-in
// controller keeps them standing on purpose.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/control/safety.h"
#include "sh/control/tracking.h"
#include "sh/robot/robot_io.h"

namespace sh::control {

// Fault injection (times in seconds of simulation; < 0: off).
struct Injection {
  double stale_state_at_s = -1;   // state updates stop reaching the controller
  double speed_spike_at_s = -1;   // a joint suddenly moves at speed_spike_rad_s
  std::string speed_spike_joint = "left_elbow_joint";
  double speed_spike_rad_s = 40.0;
  double nan_reference_at_s = -1; // a frame with NaN arrives in the stream
  double push_at_s = -1;          // an external force on push_body
  Eigen::Vector3d push_force = Eigen::Vector3d(300, 0, 0);
  double push_duration_s = 0.3;
  std::string push_body = "torso_link";
  double controller_stall_at_s = -1;  // the controller stops producing commands (a hung thread)
  double estop_at_s = -1;             // the operator presses the e-stop
};

struct RunOptions {
  double control_hz = 50.0;
  QueueOptions queue;
  SafetyOptions safety = simulation_safety();  // the simulator's state is never late
  double settle_s = 0.5;        // standing at the default pose before the stream starts
  double tail_s = 1.5;          // after the stream ends (the queue blends back to default)
  double stream_chunk_s = 2.0;  // frames per pushed chunk
  double stream_lead_s = 0.3;   // push the next chunk when less than this is buffered
  int repeats = 1;
  double gap_s = 1.0;           // silence between repeats
  double memory_sample_s = 30.0;// RSS sampled every this many simulated seconds
  double fall_height_m = 0.45;  // pelvis below this counts as fallen (ground truth)
  Injection inject;
  // Called at frame_hz of simulated time (e.g. a video recorder's add_frame); empty: none.
  std::function<void()> on_frame;
  double frame_hz = 25.0;
};

struct RunResult {
  double sim_time_s = 0, wall_time_s = 0, real_time_factor = 0;
  // The same per CPU second of this thread (what one free core would give; the wall-clock
  // factor drops when the machine is shared).
  double cpu_time_s = 0, real_time_factor_cpu = 0;
  long control_ticks = 0, pd_steps = 0;
  std::map<std::string, GroupError> tracking;  // "arms", "waist", "legs"
  Eigen::VectorXd joint_rms;                   // per joint (hardware order)
  double root_drift_m = 0, root_drift_max_m = 0;  // horizontal pelvis displacement from the start
  // Pelvis height (ground truth) against the reference's root height, while tracking [m].
  double pelvis_height_rms_m = 0, pelvis_height_max_m = 0;
  double min_base_height_m = 0, max_tilt_rad = 0;
  double leg_posture_rms_rad = 0;  // legs' distance from the default standing pose (balance work)
  double tilt_exceeded_s = -1;     // first time the true pelvis tilt passed safety.max_tilt_rad
  bool fell = false;
  double fall_time_s = -1;
  double damping_time_s = 0;  // time spent in damping
  Fault fault = Fault::kNone;
  std::string fault_detail;
  double fault_time_s = -1;        // when the monitor latched damping
  double first_damping_command_s = -1;  // when the first damping command was sent
  double injection_time_s = -1;    // when the injected fault happened
  // Commands whose raw targets (before the monitor's final clamp) were outside the joint
  // limits, and the entries the clamp changed.
  long commands_sent = 0, commands_outside_limits = 0, guard_clamps = 0;
  long queue_jumps = 0, nonfinite_torques = 0, mujoco_warnings = 0;
  std::vector<std::pair<double, double>> rss_mb;  // (sim time, resident memory)
  nlohmann::json to_json() const;
};

// Runs against any robot::RobotIO; ground truth (falls, drift) is reported when the robot has
// it (a simulator), and the push and joint-kick injections need one.
RunResult run_closed_loop(robot::RobotIO& robot, Controller& controller, const JointGains& gains,
                          const ReferenceMotion& refs, const RunOptions& options);

// Resident set size of this process [MB] (from /proc/self/statm; 0 if unavailable).
double resident_memory_mb();

}  // namespace sh::control
