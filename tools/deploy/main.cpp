// socialhumanoid-deploy: robot references streamed to the Unitree G1 over DDS (docs/deploy.md).
//
//   socialhumanoid deploy --refs g1.npz|FOLDER... | --text "..." | --audio speech.wav [--emotion E]
//                         [--iface eth0] [--domain 0] [--mode full|arm] [--dry-run] [--autostart]
//                         [--controller tsid|baseline|onnx:FOLDER] [--record rec.npz] [--report r.json]
//   socialhumanoid deploy --replay rec.npz ...   (the references a recording tracked, streamed again)
//
// Full mode releases Unitree's motion service and drives all 29 joints through the whole-body
// controller; arm mode drives the waist and arms on rt/arm_sdk while Unitree's controller keeps
// balance. Live mode runs speech, generation and retargeting on their own thread into the
// reference queue while the robot moves. Exit codes: 0 the references played and the stop was
// clean; 3 stopped by a fault or the operator (the report says which); 1 bad input or no robot;
// 2 usage error.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/control/controller.h"
#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/deploy/deploy.h"
#include "sh/deploy/record.h"
#include "sh/live/response.h"
#include "sh/motion/clip.h"
#include "sh/retarget/config.h"
#include "sh/robot/load.h"

namespace {

namespace fs = std::filesystem;
constexpr const char* kTool = "socialhumanoid-deploy";

struct Options {
  std::vector<std::string> refs;
  std::string text, audio, emotion = "neutral", voice = "en-us", replay;
  std::string model = SH_DEMO_MODEL_DIR, precision = "fp32";
  std::string iface, mode = "full", controller = "tsid", record, report;
  int domain = 0;
  double ramp = 3.0, max_run = 0, gap = 1.0, wait_state = 10.0, cfg = 1.8;
  bool dry_run = false, autostart = false, any_variant = false, no_release = false, quiet = false;
  int writer_cpu = -1, seed = 0;
};

// The reference files: npz files, or folders of them, in name order.
std::vector<fs::path> reference_files(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const std::string& in : inputs) {
    const fs::path p(in);
    if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else if (fs::is_directory(p)) {
      std::vector<fs::path> here;
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file() && e.path().extension() == ".npz") here.push_back(e.path());
      if (here.empty()) throw sh::Error(in, "no .npz references in this folder");
      std::sort(here.begin(), here.end());
      files.insert(files.end(), here.begin(), here.end());
    } else {
      throw sh::Error(in, "no such file or folder");
    }
  }
  return files;
}

int run(const Options& o) {
  const int inputs = (!o.refs.empty()) + (!o.text.empty()) + (!o.audio.empty()) + (!o.replay.empty());
  if (inputs != 1) throw sh::Error("--refs/--text/--audio/--replay", "give exactly one source of motion");
  if (o.mode != "full" && o.mode != "arm") throw sh::Error("--mode", "must be full or arm, not '" + o.mode + "'");
  for (const std::string& out : {o.record, o.report})
    if (!out.empty() && !fs::is_directory(fs::absolute(out).parent_path()))
      throw sh::Error(out, "the output's folder does not exist");
  if (!o.audio.empty() && !fs::is_regular_file(o.audio)) throw sh::Error(o.audio, "no such wav file");
  if (!(o.ramp >= 0.5)) throw sh::Error("--ramp", "must be at least 0.5 s");

  const sh::robot::RobotModel robot = sh::robot::load_robot("g1");
  const sh::control::JointGains gains = sh::control::g1_gains(robot);
  int window_step = 1;
  std::unique_ptr<sh::control::Controller> controller;
  try {
    controller = sh::control::make_controller(o.controller, robot, gains, &window_step);
  } catch (const std::invalid_argument& e) {
    throw sh::Error("--controller", e.what());
  }

  // Everything the references need is read before the robot is touched.
  sh::deploy::ReferenceFeed feed(50.0, 2.0, 0.3, o.gap);
  std::vector<sh::control::ReferenceMotion> files;
  for (const fs::path& f : reference_files(o.refs)) files.push_back(sh::control::read_reference_npz(f, robot, 50.0));
  std::unique_ptr<sh::generate::Generator> generator;
  sh::live::Utterance speech;
  sh::generate::GenerateOptions go;
  go.emotion = o.emotion;
  go.cfg = o.cfg;
  go.seed = static_cast<uint64_t>(o.seed);
  if (!o.text.empty() || !o.audio.empty()) {
    generator = std::make_unique<sh::generate::Generator>(sh::generate::Generator::load(o.model, "cpu", o.precision));
    generator->check(go);
    if (!o.text.empty() && sh::motion::emotion_from_name(o.emotion) < 0)
      throw sh::Error("--emotion", "speech needs one of the BEAT2 emotions, not '" + o.emotion + "'");
    if (!o.audio.empty()) speech = sh::live::load_speech(o.audio);  // text is spoken on the producer thread
  }
  sh::deploy::Recording replay;
  if (!o.replay.empty()) replay = sh::deploy::read_recording(o.replay);

  sh::deploy::DeployOptions d;
  d.dds.domain = o.domain;
  d.dds.iface = o.iface;
  d.mode = o.mode;
  d.dry_run = o.dry_run;
  d.autostart = o.autostart;
  d.expected_mode_machine = o.any_variant ? 0 : 5;
  d.release_motion_service = !o.no_release;
  d.ramp_s = o.ramp;
  d.max_run_s = o.max_run;
  d.wait_state_s = o.wait_state;
  d.writer_cpu = o.writer_cpu;
  d.queue.window_step = window_step;
  d.record = o.record;
  d.print_status = !o.quiet;

  // A replay streams the references the recording tracked again, through the controller.
  if (!o.replay.empty()) {
    if (replay.joint_names.size() != static_cast<size_t>(robot.nq()))
      throw sh::Error(o.replay, "recorded for " + std::to_string(replay.joint_names.size()) + " joints, not the G1's 29");
    for (int j = 0; j < robot.nq(); ++j)
      if (replay.joint_names[j] != robot.joints[j].name)
        throw sh::Error(o.replay, "joint " + std::to_string(j) + " is '" + replay.joint_names[j] + "', not '" +
                                      robot.joints[j].name + "'");
    if (replay.references.frames() == 0) throw sh::Error(o.replay, "the recording holds no streamed references");
    files.push_back(replay.references);
  }

  sh::deploy::Deployment deployment(robot, *controller, gains, feed, d);
  sh::deploy::stop_on_signals();
  sh::live::ResponseTiming live_timing;
  std::thread producer;
  if (generator) {
    producer = std::thread([&] {
      const sh::live::ResponsePipeline pipeline(*generator, robot, sh::body::standin_body(), sh::retarget::load_config());
      try {
        pipeline.warm_up(go);  // while the robot is found and ramped: the first response is then not cold
        if (!o.text.empty()) speech = sh::live::speak(o.text, o.emotion, o.voice);
        live_timing = pipeline.run(speech, go, [&](const sh::control::ReferenceMotion& chunk) { feed.push(chunk); });
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: live generation failed: %s\n", kTool, e.what());
        deployment.request_stop(std::string("live generation failed: ") + e.what());
      }
      feed.end_utterance();
      feed.close();
    });
  } else {
    for (const auto& m : files) {
      feed.push(m);
      feed.end_utterance();
    }
    feed.close();
  }
  const auto t0 = std::chrono::steady_clock::now();
  sh::deploy::DeployResult r;
  try {
    r = deployment.run();
  } catch (...) {
    if (producer.joinable()) producer.join();
    throw;
  }
  if (producer.joinable()) producer.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const auto& tr = r.tracking;
  std::printf("deploy (%s mode%s, domain %d%s): %s; streamed %.1f s, %s\n", o.mode.c_str(), o.dry_run ? ", dry run" : "",
              o.domain, o.iface.empty() ? "" : (", " + o.iface).c_str(), r.release.c_str(), r.streamed_s,
              r.stop_reason.c_str());
  std::printf("tracking RMS [rad]: arms %.4f, waist %.4f, legs %.4f; writer period p50 %.3f p99 %.3f max %.3f ms "
              "(SCHED_FIFO %s); state age p99 %.2f ms; controller p99 %.2f ms\n",
              tr.at("arms").rms, tr.at("waist").rms, tr.at("legs").rms, r.writer_period.p50_ms, r.writer_period.p99_ms,
              r.writer_period.max_ms, r.realtime_scheduling ? "on" : "not permitted", r.state_age.p99_ms,
              r.control_compute.p99_ms);
  std::printf("states %ld (CRC failures %ld), commands written %ld (refused %ld, write max %.2f ms); queue depth max "
              "%.2f s, jumps %ld%s\n",
              r.states_received, r.crc_failures, r.commands_written, r.commands_refused, r.write_call.max_ms,
              r.queue_depth_max_s, r.queue_jumps,
              generator ? (", speech to first reference " + std::to_string(live_timing.first_chunk_s * 1e3) + " ms").c_str() : "");
  if (!o.report.empty()) {
    sh::Report report("deploy");
    report.inputs()["refs"] = o.refs;
    report.inputs()["text"] = o.text;
    report.inputs()["audio"] = o.audio;
    report.inputs()["replay"] = o.replay;
    report.config() = {{"mode", o.mode}, {"domain", o.domain}, {"iface", o.iface}, {"dry_run", o.dry_run},
                       {"controller", o.controller}, {"emotion", o.emotion}, {"ramp_s", o.ramp},
                       {"autostart", o.autostart}, {"writer_hz", d.writer_hz}, {"control_hz", d.control_hz}};
    report.metrics() = r.to_json();
    nlohmann::json joints = nlohmann::json::object();
    for (int j = 0; j < robot.nq() && j < r.joint_rms.size(); ++j) joints[robot.joints[j].name] = r.joint_rms[j];
    report.metrics()["joint_rms_rad"] = joints;
    if (generator) {
      report.metrics()["live"] = {{"speech_s", speech.duration_s}, {"synthesis_s", speech.synthesis_s},
                                  {"speech_to_first_chunk_s", live_timing.first_chunk_s},
                                  {"generate_s", live_timing.generate_s}, {"retarget_s", live_timing.retarget_s},
                                  {"windows", live_timing.windows}, {"reference_frames", live_timing.reference_frames}};
    }
    if (!o.record.empty()) report.outputs()["record"] = o.record;
    report.add_timing("total", wall);
    report.doc()["machine"] = sh::machine_summary();
    report.write(o.report);
  }
  return r.completed ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Stream robot references (files, or a live spoken response) to the Unitree G1 over DDS"};
  Options o;
  app.add_option("--refs", o.refs, "robot reference npz files or folders of them, played back to back");
  app.add_option("--text", o.text, "live: speak this and gesture while speaking");
  app.add_option("--audio", o.audio, "live: gesture to this speech (wav)");
  app.add_option("--emotion", o.emotion, "live: the emotion (a BEAT2 name)")->capture_default_str();
  app.add_option("--voice", o.voice, "live: espeak-ng voice")->capture_default_str();
  app.add_option("--model", o.model, "live: the generator (a train-gen run folder)")->capture_default_str();
  app.add_option("--precision", o.precision, "live: fp32, bf16 or int8")->capture_default_str();
  app.add_option("--cfg", o.cfg, "live: guidance scale")->capture_default_str();
  app.add_option("--seed", o.seed, "live: generation seed")->capture_default_str();
  app.add_option("--replay", o.replay, "a deploy recording (--record): the references it streamed are streamed again, through the controller");
  app.add_option("--iface", o.iface, "network interface wired to the robot (e.g. eth0; lo for the sim bridge)");
  app.add_option("--domain", o.domain, "DDS domain (0 = the robot; the sim bridge's default is 1)")->capture_default_str();
  app.add_option("--mode", o.mode, "full (low-level, after releasing the motion service) or arm (rt/arm_sdk)")
      ->capture_default_str();
  app.add_option("--controller", o.controller, "tsid, baseline or onnx:FOLDER")->capture_default_str();
  app.add_flag("--dry-run", o.dry_run, "everything but sending commands (and no release)");
  app.add_flag("--autostart", o.autostart, "start and go without the operator (simulators, tests)");
  app.add_flag("--any-variant", o.any_variant, "accept a G1 that does not report mode_machine 5 (g1_29dof_rev_1_0)");
  app.add_flag("--no-release", o.no_release, "do not call the MotionSwitcher (the robot is already in debug mode)");
  app.add_option("--ramp", o.ramp, "seconds of the ramp to the default pose")->capture_default_str();
  app.add_option("--gap", o.gap, "seconds standing between reference files")->capture_default_str();
  app.add_option("--max-run", o.max_run, "stop after this many seconds of streaming (0: when done)")->capture_default_str();
  app.add_option("--wait-state", o.wait_state, "seconds to wait for the robot's first state")->capture_default_str();
  app.add_option("--writer-cpu", o.writer_cpu, "pin the 500 Hz writer to this CPU");
  app.add_option("--record", o.record, "npz of every writer period's state and command");
  app.add_option("--report", o.report, "JSON report");
  app.add_flag("--quiet", o.quiet, "no status line each second");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return sh::run_tool(kTool, [&] { return run(o); });
}
