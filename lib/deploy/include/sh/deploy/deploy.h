// Streaming to the G1 over DDS: the state machine, a 500 Hz writer and a 50 Hz control thread.
//
//   wait for LowState (and a known mode_machine) -> release Unitree's motion service (full
//   mode) -> damping until the operator starts -> ramp_s linear ramp from the measured pose to
//   the default pose, through the controller -> hold until the operator says go -> stream
//   references -> damping (kp 0, kd 8) for damping_hold_s on stop, fault, SIGINT or e-stop -> exit
//
// The writer thread (SCHED_FIFO where permitted, absolute-time sleeps) owns the wire: every
// period it takes the newest LowState, runs the safety monitor's state and command-age checks,
// picks the phase's command (the control thread's latest from the ramp on), guards it into the
// limits, packs it with its CRC and writes rt/lowcmd, and records the state, the command and the
// reference it tracks. A fault seen in a period is answered by damping in that same period.
// The control thread (SCHED_FIFO below the writer where permitted) ticks the controller at 50 Hz
// from the ramp on: on the ramp's poses (a standing robot keeps its balance through the
// whole-body controller; the vendor's plain PD ramp let the simulated G1 fall), then on the
// ReferenceQueue's window. It hands each command over through a latest-value buffer; its
// reference and command checks run on the same monitor under a lock, and a command that fails
// them is not handed over.
//
// Arm mode drives the waist and arms on rt/arm_sdk while Unitree's own controller balances: no
// release, legs disabled in the message, the blend weight (slot 29's q) ramped 0 -> 1 over ramp_s
// and back to 0 over 2 s at the end; a fault drops the weight to 0 at once (Unitree's controller
// takes the arms back) instead of damping.
//
// The operator: the remote's start button (or `autostart`) starts, A says go (also when pressed
// early), select is the e-stop (the fault kEstop); request_stop() (SIGINT, a program) stops from
// any thread. Ctrl-C during the MotionSwitcher release takes effect once the release returns.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/control/safety.h"
#include "sh/control/tracking.h"
#include "sh/deploy/dds.h"
#include "sh/deploy/feed.h"
#include "sh/robot/model.h"

namespace sh::deploy {

enum class Phase { kWaitState, kDamping, kRamp, kHold, kStream, kStop, kDone };
const char* phase_name(Phase p);  // "wait_state", "damping", "ramp", "hold", "stream", "stop", "done"

struct DeployOptions {
  DdsOptions dds;
  std::string mode = "full";          // full: rt/lowcmd after releasing the motion service; arm: rt/arm_sdk
  bool dry_run = false;               // everything but writing commands
  int expected_mode_machine = 5;      // g1_29dof_rev_1_0; 0 = accept any variant
  double wait_state_s = 10.0;         // no LowState within this: give up
  bool release_motion_service = true; // full mode: the MotionSwitcher release loop
  double release_timeout_s = 2.0;     // per RPC; no answer = no service (a simulator, debug mode)
  bool autostart = false;             // start and go without the operator
  double ramp_s = 3.0;                // to the default pose (arm mode: the weight 0 -> 1)
  double arm_release_s = 2.0;         // arm mode: weight 1 -> 0 at the end
  double damping_hold_s = 0.5;        // damping before exiting
  double tail_s = 1.5;                // standing after the last reference before stopping
  double max_run_s = 0;               // stop after this long streaming (0: when references end)
  double writer_hz = 500.0, control_hz = 50.0;
  int writer_priority = 80;           // SCHED_FIFO priority of the writer (when permitted); the
                                      // control thread runs at 10 below (0: both normal)
  int writer_cpu = -1;                // pin the writer to this CPU (-1: no pinning)
  control::SafetyOptions safety = control::hardware_safety();
  int max_crc_failures = 5;           // corrupt states in a row that trip corrupt_state (10 ms)
  control::QueueOptions queue;
  std::filesystem::path record;       // npz of every period's state and command (empty: none)
  bool print_status = true;           // one status line per second on stderr
};

struct PeriodStats {
  double p50_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
  long samples = 0;
};

struct DeployResult {
  bool completed = false;       // the references played and the stop was clean
  std::string stop_reason;      // "references done", "operator", "fault: ...", "max_run_s"
  control::Fault fault = control::Fault::kNone;
  std::string fault_detail;
  double fault_time_s = -1;          // since the writer started [s]
  double first_damping_s = -1;       // first damping (or weight-0) command after the fault/stop
  double stop_request_s = -1;        // when the stop was asked for
  std::string release;               // what the MotionSwitcher release did
  int mode_machine = 0;
  long states_received = 0, crc_failures = 0, commands_written = 0, periods = 0;
  long commands_refused = 0;         // writes DDS refused (a reliable writer never blocks the loop)
  long control_ticks = 0, guard_clamps = 0, queue_jumps = 0;
  PeriodStats writer_period;         // the writer's wake-to-wake period
  PeriodStats state_age;             // age of the state a command was computed from
  PeriodStats control_compute;       // the controller's time per tick
  PeriodStats write_call;            // how long each DDS write took
  double queue_depth_max_s = 0;
  double streamed_s = 0;
  bool realtime_scheduling = false;  // SCHED_FIFO granted to the writer
  bool control_realtime = false;     // and to the control thread (10 below the writer)
  std::map<std::string, control::GroupError> tracking;
  Eigen::VectorXd joint_rms;
  double first_reference_s = -1;     // when the first reference frame reached the queue
  nlohmann::json to_json() const;
};

class Deployment {
 public:
  // The controller, gains and model stay owned by the caller and outlive run().
  Deployment(const robot::RobotModel& model, control::Controller& controller, const control::JointGains& gains,
             ReferenceFeed& feed, DeployOptions options);
  ~Deployment();

  // Blocks until done; throws std::runtime_error (no state, wrong variant, release refused)
  // before any command is written.
  DeployResult run();
  // From any thread, also a signal handler's flag watcher: stop (damping, then exit).
  void request_stop(const std::string& why);
  Phase phase() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// SIGINT / SIGTERM stop a running Deployment (damping, the record written, a clean exit); a
// second signal exits at once. Installs the process's handlers.
void stop_on_signals();

}  // namespace sh::deploy
