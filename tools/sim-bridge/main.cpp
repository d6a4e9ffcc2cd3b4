// socialhumanoid-sim-bridge: the G1 in MuJoCo speaking the robot's DDS topics (rt/lowcmd,
// rt/arm_sdk, rt/lowstate, rt/secondary_imu, the MotionSwitcher), as unitree_mujoco does, so
// `socialhumanoid deploy` (or unitree_sdk2 programs) run against it unmodified (docs/deploy.md).
//
//   socialhumanoid sim-bridge [--domain 1] [--iface lo] [--lockstep] [--physics realistic|ideal]
//                             [--motion-service ai|""] [--duration S] [--idle-exit S]
//                             [--drop P] [--delay S] [--corrupt-crc-at T] [--nan-at T] [--stop-at T]
//                             [--select-at T]
//                             [--report r.json]
//
// Runs until SIGINT / SIGTERM, --duration of simulated time, or --idle-exit seconds without a
// command. The report has the ground truth: falls, lowest pelvis, tilt, drift.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/deploy/bridge.h"

namespace {

namespace fs = std::filesystem;
constexpr const char* kTool = "socialhumanoid-sim-bridge";
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Options {
  int domain = 1;
  std::string iface = "lo", physics = "realistic", motion_service = "ai", report, model = "g1";
  bool lockstep = false, no_crc_check = false;
  double duration = 0, idle_exit = 0, latency = 0.002;
  double drop = 0, delay = 0, corrupt_crc_at = -1, nan_at = -1, stop_at = -1, select_at = -1;
  unsigned seed = 1;
  int mode_machine = 5;
};

int run(const Options& o) {
  if (o.physics != "realistic" && o.physics != "ideal")
    throw sh::Error("--physics", "must be realistic or ideal, not '" + o.physics + "'");
  if (!(o.drop >= 0 && o.drop < 1)) throw sh::Error("--drop", "must be in [0, 1)");
  if (!(o.delay >= 0 && o.delay <= 1)) throw sh::Error("--delay", "must be in [0, 1] s");
  if (o.mode_machine < 1 || o.mode_machine > 255) throw sh::Error("--mode-machine", "must be in 1..255");
  if (!o.report.empty() && !fs::is_directory(fs::absolute(o.report).parent_path()))
    throw sh::Error(o.report, "the report's folder does not exist");
  if (o.model != "g1" && !fs::is_regular_file(o.model)) throw sh::Error(o.model, "no such MJCF file");
  sh::deploy::BridgeOptions b;
  b.dds.domain = o.domain;
  b.dds.iface = o.iface;
  b.sim = o.physics == "realistic" ? sh::sim::SimOptions::realistic(o.latency, o.seed) : sh::sim::SimOptions{};
  b.sim.model = o.model;
  b.lockstep = o.lockstep;
  b.motion_service = o.motion_service;
  b.check_crc = !o.no_crc_check;
  b.duration_s = o.duration;
  b.idle_exit_s = o.idle_exit;
  b.faults = {o.drop, o.delay, o.corrupt_crc_at, o.nan_at, o.stop_at, o.select_at};
  b.seed = o.seed;
  b.mode_machine = o.mode_machine;
  sh::deploy::SimBridge bridge(b);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  std::fprintf(stderr, "%s: G1 (%s physics, %s) on DDS domain %d, interface %s; motion service '%s'\n", kTool,
               o.physics.c_str(), o.lockstep ? "lockstep" : "real time", o.domain, o.iface.c_str(),
               o.motion_service.c_str());
  const sh::deploy::BridgeResult r = bridge.run(&g_stop);
  std::printf("simulated %.1f s in %.1f s; %ld steps, %ld states published, %ld commands (%ld failed the CRC, %ld while "
              "the motion service was active), %ld arm_sdk; falls %d, lowest pelvis %.3f m, max tilt %.3f rad (%s)\n",
              r.sim_time_s, r.wall_time_s, r.steps, r.states_published, r.commands_received, r.commands_rejected,
              r.commands_ignored, r.arm_sdk_received, r.fell ? 1 : 0, r.min_base_height_m, r.max_tilt_rad,
              r.exit_reason.c_str());
  if (!o.report.empty()) {
    sh::Report report("sim-bridge");
    report.config() = {{"domain", o.domain}, {"iface", o.iface}, {"physics", o.physics}, {"lockstep", o.lockstep},
                       {"motion_service", o.motion_service}, {"drop", o.drop}, {"delay_s", o.delay},
                       {"corrupt_crc_at_s", o.corrupt_crc_at}, {"nan_at_s", o.nan_at}, {"stop_at_s", o.stop_at}, {"select_at_s", o.select_at},
                       {"seed", o.seed}, {"model", o.model},
                       {"mode_machine", o.mode_machine}};
    report.metrics() = r.to_json();
    report.doc()["machine"] = sh::machine_summary();
    report.write(o.report);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The G1 in MuJoCo on the robot's DDS topics, for the deploy tool and unitree_sdk2 programs"};
  Options o;
  app.add_option("--domain", o.domain, "DDS domain (unitree_mujoco's default 1)")->capture_default_str();
  app.add_option("--iface", o.iface, "network interface")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, "one PD period per received command (tests) instead of real time");
  app.add_option("--physics", o.physics, "realistic (1 kHz, friction, point feet, IMU noise) or ideal")->capture_default_str();
  app.add_option("--latency", o.latency, "the realistic bench's sensor latency [s]")->capture_default_str();
  app.add_option("--model", o.model, "g1 (built-in) or the official MJCF")->capture_default_str();
  app.add_option("--motion-service", o.motion_service,
                 "the motion service active at start (released by the MotionSwitcher; empty: debug mode)")
      ->capture_default_str();
  app.add_option("--mode-machine", o.mode_machine, "the G1 variant reported (5 = g1_29dof_rev_1_0)")->capture_default_str();
  app.add_flag("--no-crc-check", o.no_crc_check,
               "accept rt/lowcmd messages without a valid CRC (rt/arm_sdk is never checked: Unitree's example sends none)");
  app.add_option("--duration", o.duration, "stop after this many simulated seconds (0: never)")->capture_default_str();
  app.add_option("--idle-exit", o.idle_exit, "stop when no command came for this many seconds (0: never)")
      ->capture_default_str();
  app.add_option("--drop", o.drop, "fault: share of states dropped")->capture_default_str();
  app.add_option("--delay", o.delay, "fault: states published this much later [s]")->capture_default_str();
  app.add_option("--corrupt-crc-at", o.corrupt_crc_at, "fault: wrong CRC from this simulated time on [s]");
  app.add_option("--nan-at", o.nan_at, "fault: a NaN joint position from this simulated time on [s]");
  app.add_option("--stop-at", o.stop_at, "fault: no states from this simulated time on [s]");
  app.add_option("--select-at", o.select_at, "the remote's select button (the e-stop) held from this simulated time on [s]");
  app.add_option("--seed", o.seed, "seed of the noise and the drops")->capture_default_str();
  app.add_option("--report", o.report, "JSON report");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return sh::run_tool(kTool, [&] { return run(o); });
}
