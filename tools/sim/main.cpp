// socialhumanoid-sim: robot references executed on the G1 in MuJoCo 2.2.2 by a whole-body
// controller, faster than real time (docs/simulation.md).
//
//   socialhumanoid sim --refs robot.npz [--controller tsid|baseline|onnx:FOLDER] [--model g1|MJCF]
//                      [--physics realistic|ideal] [--latency S] [--seed N]
//                      [--repeat N] [--gap S] [--report r.json] [--video v.mp4]
//
// Prints and reports tracking error per joint group (arms, waist, legs), root drift, falls,
// time in damping, the real-time factor and memory. Every input is checked before the run and
// nothing is written when one is bad. Exit codes: 0 done (also when the robot fell: that is a
// result, in the report); 1 bad input or a failure ("<file>: <problem>"); 2 usage error.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/controller.h"
#include "sh/control/reference.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/sim/simulator.h"
#include "sh/sim/video.h"

namespace {

namespace fs = std::filesystem;
constexpr const char* kTool = "socialhumanoid-sim";

struct Options {
  std::string refs, controller = "tsid", model = "g1", report, video, physics = "realistic";
  int repeat = 1;
  double gap = 1.0, timestep = -1, settle = 0.5, tail = 1.5, latency = 0.002;
  int substeps = -1;
  unsigned seed = 1;
};

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  // Check everything before simulating.
  if (!o.video.empty()) {
    if (fs::path(o.video).extension() != ".mp4") throw sh::Error(o.video, "--video must name an .mp4 file");
    if (!fs::is_directory(fs::absolute(o.video).parent_path())) throw sh::Error(o.video, "the video's folder does not exist");
  }
  if (o.repeat < 1) throw sh::Error("--repeat", "must be >= 1");
  if (!(o.gap >= 0)) throw sh::Error("--gap", "must be >= 0 s");
  if (o.physics != "realistic" && o.physics != "ideal")
    throw sh::Error("--physics", "must be realistic or ideal, not '" + o.physics + "'");
  if (!(o.latency >= 0 && o.latency <= 0.004 + 1e-12)) throw sh::Error("--latency", "must be in [0, 0.004] s");
  // The realistic bench steps physics and the motor PD at 1 kHz (2 steps per command period).
  sh::sim::SimOptions sim_options =
      o.physics == "realistic" ? sh::sim::SimOptions::realistic(o.latency, o.seed) : sh::sim::SimOptions{};
  const double timestep = o.timestep > 0 ? o.timestep : sim_options.mjcf.timestep;
  const int substeps = o.substeps > 0 ? o.substeps : sim_options.physics_substeps;
  if (!(timestep > 0 && timestep <= 0.01)) throw sh::Error("--timestep", "must be in (0, 0.01] s");
  if (substeps < 1) throw sh::Error("--substeps", "must be >= 1");
  const double pd = timestep * substeps;
  if (std::abs(std::round(0.02 / pd) * pd - 0.02) > 1e-9)
    throw sh::Error("--timestep", "timestep x substeps must divide the 20 ms control period");
  if (!o.report.empty()) {
    const fs::path parent = fs::absolute(o.report).parent_path();
    if (!fs::is_directory(parent)) throw sh::Error(o.report, "the report's folder does not exist");
  }
  if (o.controller != "tsid" && o.controller != "baseline" && o.controller.rfind("onnx:", 0) != 0)
    throw sh::Error("--controller", "unknown controller '" + o.controller + "' (tsid, baseline or onnx:FOLDER)");
  if (o.controller == "onnx:")
    throw sh::Error("--controller", "onnx: needs SONIC's policy folder (model_encoder.onnx, model_decoder.onnx), e.g. onnx:GEAR-SONIC");
  if (o.model != "g1" && !fs::is_regular_file(o.model)) throw sh::Error(o.model, "no such MJCF file");

  sim_options.model = o.model;
  sim_options.mjcf.timestep = timestep;
  sim_options.physics_substeps = substeps;
  sh::sim::Simulator sim(sim_options);
  const sh::control::JointGains gains = sh::control::g1_gains(sim.robot());
  const sh::control::ReferenceMotion refs = sh::control::read_reference_npz(o.refs, sim.robot(), 50.0);

  sh::control::RunOptions run_options;
  run_options.repeats = o.repeat;
  run_options.gap_s = o.gap;
  run_options.settle_s = o.settle;
  run_options.tail_s = o.tail;
  const std::unique_ptr<sh::control::Controller> controller =
      sh::control::make_controller(o.controller, sim.robot(), gains, &run_options.queue.window_step);

  std::unique_ptr<sh::sim::VideoRecorder> video;
  if (!o.video.empty()) {
    video = std::make_unique<sh::sim::VideoRecorder>(sim, o.video, 480, 360, 25.0);
    run_options.on_frame = [&] { video->add_frame(sim); };
    run_options.frame_hz = video->fps();
  }
  const sh::control::RunResult r = sh::control::run_closed_loop(sim, *controller, gains, refs, run_options);
  if (video) video->finish();

  const sh::control::ReferenceStance stance = sh::control::reference_stance(refs, sim.robot());
  const auto& tr = r.tracking;
  std::printf("%s: %d frames at 50 Hz (%.1f s) x %d, controller %s, model %s\n", o.refs.c_str(), refs.frames(),
              refs.frames() / 50.0, o.repeat, controller->name().c_str(), sim.robot().source.c_str());
  std::printf("tracking RMS [rad]: arms %.4f (max %.3f), waist %.4f (max %.3f), legs %.4f (max %.3f); "
              "pelvis height %.4f m (max %.3f)\n",
              tr.at("arms").rms, tr.at("arms").max, tr.at("waist").rms, tr.at("waist").max, tr.at("legs").rms,
              tr.at("legs").max, r.pelvis_height_rms_m, r.pelvis_height_max_m);
  std::printf("reference stance: feet tilted %.3f rad RMS (max %.3f), %.2f-%.2f m apart, travel up to %.2f m, "
              "moving %.0f %% of the time\n", stance.foot_tilt_rms_rad, stance.foot_tilt_max_rad, stance.stance_width_min_m,
              stance.stance_width_max_m, stance.foot_travel_max_m, 100 * stance.foot_moving_share);
  std::printf("root drift %.3f m (max %.3f), lowest pelvis %.3f m, max tilt %.3f rad, falls %d%s\n", r.root_drift_m,
              r.root_drift_max_m, r.min_base_height_m, r.max_tilt_rad, r.fell ? 1 : 0,
              r.fell ? (" (at " + std::to_string(r.fall_time_s) + " s)").c_str() : "");
  std::printf("damping %.3f s%s%s; commands sent %ld, outside limits %ld, clamped entries %ld\n", r.damping_time_s,
              r.fault == sh::control::Fault::kNone ? "" : ", fault ",
              r.fault == sh::control::Fault::kNone ? "" : (std::string(sh::control::fault_name(r.fault)) + ": " + r.fault_detail).c_str(),
              r.commands_sent, r.commands_outside_limits, r.guard_clamps);
  std::printf("simulated %.1f s in %.2f s wall (%.2f s CPU, one thread): real-time factor %.1f (%.1f per CPU second); "
              "memory %.1f MB -> %.1f MB\n", r.sim_time_s, r.wall_time_s, r.cpu_time_s, r.real_time_factor,
              r.real_time_factor_cpu, r.rss_mb.front().second, r.rss_mb.back().second);

  if (!o.report.empty()) {
    sh::Report report("sim");
    report.inputs()["refs"] = o.refs;
    report.inputs()["frames"] = refs.frames();
    report.inputs()["model"] = o.model;
    report.inputs()["model_source"] = sim.robot().source;
    report.config()["controller"] = o.controller;
    report.config()["repeat"] = o.repeat;
    report.config()["gap_s"] = o.gap;
    report.config()["physics"] = o.physics;
    report.config()["latency_s"] = sim_options.realism.latency_s;
    report.config()["seed"] = o.seed;
    report.config()["timestep_s"] = timestep;
    report.config()["physics_substeps"] = substeps;
    report.config()["pd_rate_hz"] = 1.0 / pd;
    report.config()["control_rate_hz"] = 50.0;
    report.config()["window"] = run_options.queue.window;
    report.config()["window_step"] = run_options.queue.window_step;
    if (video) {
      report.outputs()["video"] = o.video;
      report.metrics()["video_frames"] = video->frames();
    }
    const nlohmann::json video_metrics = report.metrics();
    report.metrics() = r.to_json();
    if (video_metrics.is_object()) report.metrics().update(video_metrics);
    nlohmann::json joints = nlohmann::json::object();
    for (int j = 0; j < sim.robot().nq(); ++j) joints[sim.robot().joints[j].name] = r.joint_rms[j];
    report.metrics()["joint_rms_rad"] = joints;
    report.metrics()["reference_stance"] = {{"foot_tilt_rms_rad", stance.foot_tilt_rms_rad},
                                           {"foot_tilt_max_rad", stance.foot_tilt_max_rad},
                                           {"stance_width_min_m", stance.stance_width_min_m},
                                           {"stance_width_max_m", stance.stance_width_max_m},
                                           {"foot_travel_max_m", stance.foot_travel_max_m},
                                           {"foot_moving_share", stance.foot_moving_share}};
    report.add_timing("total", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    report.add_timing("simulation", r.wall_time_s);
    report.doc()["machine"] = sh::machine_summary();
    report.write(o.report);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run robot references on the G1 in MuJoCo with a whole-body controller and report how they track"};
  Options o;
  app.add_option("--refs", o.refs, "robot reference npz (socialhumanoid retarget output)")->required();
  app.add_option("--controller", o.controller,
                 "tsid (the whole-body tracker), baseline (the arms-only balance controller), "
                 "or onnx:FOLDER (SONIC's encoder/decoder pair: model_encoder.onnx + model_decoder.onnx, docs/simulation.md)")
      ->capture_default_str();
  app.add_option("--physics", o.physics,
                 "realistic (joint friction, four-point feet, IMU noise, latency; 1 kHz physics) or ideal")
      ->capture_default_str();
  app.add_option("--latency", o.latency, "sensor-to-command latency of the realistic bench [s], 0-0.004")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the realistic bench's noise")->capture_default_str();
  app.add_option("--model", o.model, "g1 (built-in description) or the official MJCF file")->capture_default_str();
  app.add_option("--repeat", o.repeat, "play the references this many times back to back")->capture_default_str();
  app.add_option("--gap", o.gap, "seconds at the default pose between repeats")->capture_default_str();
  app.add_option("--timestep", o.timestep, "physics step [s] (default: 0.001 realistic, 0.002 ideal)");
  app.add_option("--substeps", o.substeps, "physics steps per PD period (default: 2 realistic, 1 ideal)");
  app.add_option("--settle", o.settle, "seconds standing before the references start")->capture_default_str();
  app.add_option("--tail", o.tail, "seconds after the references end")->capture_default_str();
  app.add_option("--report", o.report, "JSON report");
  app.add_option("--video", o.video, "MP4 of the run (480 x 360, 25 fps, H.264; software rendering makes the run slower than real time)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return sh::run_tool(kTool, [&] { return run(o); });
}
