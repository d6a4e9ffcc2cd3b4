// The G1 in MuJoCo speaking the robot's DDS topics, as unitree_mujoco's bridge does
// (review-robot.md 3.3), so the deploy tool runs unmodified against a simulator:
//
//   rt/lowcmd      LowCmd_ in: CRC-checked, the newest applied in every physics period as
//                  tau + kp (q - q_meas) + kd (dq - dq_meas) (mode-0 motors free)
//   rt/arm_sdk     LowCmd_ in: waist and arm targets blended over the stand-in motion service's
//                  own command with the weight in slot 29 (Unitree's controller keeps balance)
//   rt/lowstate    LowState_ out at the PD rate (500 Hz): q, dq, tau_est, the pelvis IMU, tick,
//                  mode_machine 5, CRC
//   rt/secondary_imu  IMUState_ out: the torso IMU
//   rt/api/motion_switcher/*  the MotionSwitcher service: the motion service (a standing
//                  whole-body tracker at the default pose) is active until released
//
// Pacing: real time (one PD period per period of the wall clock) or lockstep (one period per
// received command, for tests: the simulation then runs exactly as fast as the deploy writes;
// with no command yet the state is republished every period). Faults for the tests: dropped or
// delayed states, a corrupt CRC, a NaN joint, no more states from a given simulated time, or the
// remote's select button (the operator's e-stop) pressed.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "sh/deploy/dds.h"
#include "sh/sim/simulator.h"

namespace sh::deploy {

struct BridgeFaults {
  double drop_rate = 0;          // share of states not published (random, seeded)
  double delay_s = 0;            // every state published this much later (wall clock)
  double corrupt_crc_at_s = -1;  // from this simulated time on, states carry a wrong CRC
  double nan_at_s = -1;          // from this simulated time on, joint 0's q is NaN (valid CRC)
  double stop_at_s = -1;         // from this simulated time on, nothing is published
  double select_at_s = -1;       // from this simulated time on, the remote's select is held (the e-stop)
};

struct BridgeOptions {
  DdsOptions dds{1, "lo", 80};   // unitree_mujoco's defaults; DDS threads SCHED_FIFO 80 where permitted
  int realtime_priority = 85;    // the physics and publishing loop (0: normal scheduling)
  sim::SimOptions sim = sim::SimOptions::realistic();
  bool lockstep = false;
  std::string motion_service = "ai";  // active at start; "" = released (the robot in debug mode)
  bool check_crc = true;
  int mode_machine = 5;
  double idle_exit_s = 0;        // exit when commands stop for this long after the first (0: never)
  double duration_s = 0;         // exit after this much simulated time (0: never)
  double fall_height_m = 0.45;   // pelvis below this counts as a fall
  BridgeFaults faults;
  unsigned seed = 1;
};

struct BridgeResult {
  double sim_time_s = 0, wall_time_s = 0;
  long steps = 0, states_published = 0, commands_received = 0, commands_rejected = 0;
  long commands_ignored = 0;     // rt/lowcmd while the motion service was active
  long arm_sdk_received = 0;
  // Ground truth while the robot was controlled: some motor commanded with kp > 0 (damping, kp 0
  // everywhere, lets it sink on purpose and is counted apart).
  bool fell = false;
  double fall_time_s = -1, min_base_height_m = 0, max_tilt_rad = 0, root_drift_max_m = 0;
  double controlled_s = 0, damped_s = 0;  // simulated time under control / with all kp zero
  std::string motion_service;    // at the end
  std::string exit_reason;
  bool realtime = false;         // the loop got SCHED_FIFO
  nlohmann::json to_json() const;
};

class SimBridge {
 public:
  explicit SimBridge(const BridgeOptions& options);
  ~SimBridge();
  // Runs until `stop` (may be null) turns true, or an exit condition of the options.
  BridgeResult run(const std::atomic<bool>* stop = nullptr);
  sim::Simulator& simulator();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::deploy
