// socialhumanoid demo: the main job end to end on the built-in defaults.
//
// A sentence and an emotion become espeak-ng speech (with the emotion's prosody, as the
// synthetic corpus speaks it); the shipped generator (models/demo: trained on the tiny
// synthetic corpus by experiments/tiny-generation/run.sh) turns the speech into full-body
// motion, one network step per window; the motion is retargeted to the Unitree G1 (50 Hz,
// GMR-style IK); the G1 executes it in MuJoCo on the realistic test bench (joint friction,
// four-point feet, IMU noise, 2 ms latency) under the whole-body tracker; the human and the
// physically simulated G1 are rendered side by side into an MP4 with the speech. Every stage's
// time goes into the report; the paths are printed at the end.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/control/g1_gains.h"
#include "sh/control/loop.h"
#include "sh/control/tsid.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/generate/generator.h"
#include "sh/io/config.h"
#include "sh/io/wav.h"
#include "sh/motion/clip.h"
#include "sh/motion/frame333.h"
#include "sh/render/video.h"
#include "sh/retarget/config.h"
#include "sh/retarget/output.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/load.h"
#include "sh/sim/simulator.h"
#include "sh/speech/tts.h"
#include "sh/synthetic/corpus.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string text = "It is so good to see you again! I have been looking forward to this all week.";
  std::string emotion = "happiness";
  int speaker = 2;
  std::string model = SH_DEMO_MODEL_DIR;
  std::string voice = "en-us";
  std::string out = "out/demo";
  std::string report;
  double cfg = 1.8;
  long long seed = 0;
  int width = 1280, height = 720;
};

// The retargeted references executed by the whole-body tracker on the realistic simulator; the
// robot's own motion (ground truth, 50 Hz) from the moment the references start.
sh::retarget::RobotMotion simulate(const sh::retarget::RobotMotion& refs, sh::control::RunResult* result) {
  sh::sim::Simulator sim(sh::sim::SimOptions::realistic());
  const sh::control::JointGains gains = sh::control::g1_gains(sim.robot());
  sh::control::TsidController tsid(sim.robot(), gains);
  sh::control::ReferenceMotion in;
  in.fps = refs.fps;
  in.root_pos = refs.root_pos();
  in.root_rot = refs.root_rot();
  in.dof_pos = refs.dof_pos();
  in.dof_vel = refs.dof_vel();
  sh::control::RunOptions o;
  o.frame_hz = refs.fps;
  sh::retarget::RobotMotion out;
  out.fps = refs.fps;
  o.on_frame = [&] {
    if (sim.time() + 1e-9 < o.settle_s || static_cast<int>(out.frames.size()) >= refs.size()) return;
    const sh::robot::Truth t = sim.truth();
    const sh::robot::LowState s = sim.state();
    sh::retarget::RobotFrame f;
    f.root_pos = t.base_pos;
    f.root_rot = t.base_quat[0] < 0 ? sh::motion::Quat(-t.base_quat) : t.base_quat;
    f.dof_pos = s.q;
    f.dof_vel = s.dq;
    out.frames.push_back(f);
  };
  *result = sh::control::run_closed_loop(sim, tsid, gains, in, o);
  return out;
}

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int run(const Options& o) {
  sh::init_process(2);
  sh::Report report("demo");
  report.config() = {{"text", o.text}, {"emotion", o.emotion}, {"speaker", o.speaker}, {"model", o.model},
                     {"voice", o.voice}, {"cfg", o.cfg}, {"seed", o.seed}, {"size", {o.width, o.height}}};
  const fs::path out = o.out;
  const int emotion = sh::motion::emotion_from_name(o.emotion);
  if (emotion < 0) {
    std::string names;
    for (int e = 0; e < sh::motion::kNumEmotions; ++e) names += std::string(e ? ", " : "") + sh::motion::emotion_name(e);
    throw sh::Error("--emotion", "unknown emotion '" + o.emotion + "' (valid: " + names + ")");
  }
  auto t = std::chrono::steady_clock::now();
  const sh::generate::Generator generator = sh::generate::Generator::load(o.model);
  report.add_timing("load_model", since(t));

  // 1. Speech, with the prosody the synthetic corpus gives this emotion.
  t = std::chrono::steady_clock::now();
  sh::speech::SpeechOptions so;
  so.voice = o.voice;
  so.prosody = sh::synthetic::emotion_style(emotion).prosody;
  const sh::speech::Speech speech = sh::speech::synthesize(o.text, so);
  fs::create_directories(out);
  const fs::path wav = out / "speech.wav";
  sh::io::write_wav(wav, speech.audio);
  const sh::io::Audio audio16 = sh::io::resample(speech.audio, 16000);
  report.add_timing("speech", since(t));
  report.metrics()["speech_s"] = speech.audio.duration_s();

  // 2. Motion, window by window.
  t = std::chrono::steady_clock::now();
  sh::generate::GenerateOptions go;
  go.emotion = o.emotion;
  go.speaker = o.speaker;
  go.cfg = o.cfg;
  go.seed = static_cast<uint64_t>(o.seed);
  const sh::generate::ClipResult gen = sh::generate::generate_clip(generator, audio16.samples, go);
  const auto decoded = sh::motion::decode_frames(gen.frames);
  sh::motion::Clip human;
  human.id = "demo";
  human.poses = decoded.poses;
  human.trans = decoded.trans;
  human.fps = 30.0;
  human.betas = Eigen::VectorXd::Zero(300);
  human.emotion = emotion;
  human.speaker = o.speaker;
  human.transcript = o.text;
  const fs::path motion_npz = out / "motion.npz";
  sh::datasets::write_beat2_npz(motion_npz, human);
  report.add_timing("generate", since(t));
  report.metrics()["frames"] = human.frames();
  report.metrics()["windows"] = gen.stats.windows;
  report.metrics()["generator"] = generator.describe();

  // 3. The robot.
  t = std::chrono::steady_clock::now();
  const sh::robot::RobotModel robot = sh::robot::load_robot("g1");
  const sh::body::BodyModel& body = sh::body::standin_body();
  const sh::retarget::RetargetConfig rc = sh::retarget::load_config();
  const sh::retarget::ClipResult rt =
      sh::retarget::retarget_clip(robot, body, human.betas, human.poses, human.trans, human.fps, rc);
  const fs::path robot_npz = out / "g1.npz";
  sh::retarget::write_motion_npz(robot_npz, rt.motion, robot);
  report.add_timing("retarget", since(t));

  // 4. The G1 in physics.
  t = std::chrono::steady_clock::now();
  sh::control::RunResult sim_result;
  const sh::retarget::RobotMotion simulated = simulate(rt.motion, &sim_result);
  const fs::path sim_npz = out / "g1_sim.npz";
  sh::retarget::write_motion_npz(sim_npz, simulated, robot);
  report.add_timing("simulate", since(t));
  report.metrics()["simulation"] = {
      {"fell", sim_result.fell},
      {"fault", sh::control::fault_name(sim_result.fault)},
      {"tracking_rms_rad", {{"arms", sim_result.tracking.at("arms").rms},
                            {"waist", sim_result.tracking.at("waist").rms},
                            {"legs", sim_result.tracking.at("legs").rms}}},
      {"pelvis_height_rms_m", sim_result.pelvis_height_rms_m},
      {"real_time_factor_cpu", sim_result.real_time_factor_cpu}};

  // 5. The video: the human and the simulated G1.
  t = std::chrono::steady_clock::now();
  sh::render::FrameOptions fo;
  fo.width = o.width;
  fo.height = o.height;
  // The robot's reference ends with a transition back to rest; the video keeps to the speech.
  fo.max_duration_s = speech.audio.duration_s();
  const fs::path video = out / "demo.mp4";
  const sh::render::VideoStats vs = sh::render::render_side_by_side(body, human, robot, simulated, wav, video, fo);
  report.add_timing("render", since(t));
  report.metrics()["video"] = {{"frames", vs.frames}, {"duration_s", vs.duration_s}, {"frames_per_s", vs.frames_per_s},
                               {"audio", vs.audio}};

  for (const auto& [name, path] : std::vector<std::pair<std::string, fs::path>>{
           {"speech", wav}, {"motion", motion_npz}, {"robot", robot_npz}, {"robot_simulated", sim_npz}, {"video", video}}) {
    report.outputs()[name] = path.string();
  }
  const fs::path report_file = o.report.empty() ? out / "report.json" : fs::path(o.report);
  report.outputs()["report"] = report_file.string();
  report.doc()["machine"] = sh::machine_summary();
  report.write(report_file);
  std::printf("\"%s\" (%s): %.2f s of speech, %d frames of motion in %d windows, %d robot frames, %d video frames\n",
              o.text.c_str(), o.emotion.c_str(), speech.audio.duration_s(), human.frames(), gen.stats.windows,
              static_cast<int>(rt.motion.frames.size()), vs.frames);
  std::printf("  G1 in MuJoCo (realistic bench, whole-body tracker): %s, tracking RMS arms %.3f, waist %.3f, legs %.3f rad, "
              "pelvis height %.3f m\n", sim_result.fell ? "FELL" : "no fall", sim_result.tracking.at("arms").rms,
              sim_result.tracking.at("waist").rms, sim_result.tracking.at("legs").rms, sim_result.pelvis_height_rms_m);
  std::printf("  speech  %s\n  motion  %s\n  robot   %s\n  sim     %s\n  video   %s\n  report  %s\n", wav.c_str(),
              motion_npz.c_str(), robot_npz.c_str(), sim_npz.c_str(), video.c_str(), report_file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The main job end to end: a sentence and an emotion to speech, motion, the G1 and a video"};
  Options o;
  app.add_option("--text", o.text, "the sentence to say")->capture_default_str();
  app.add_option("--emotion", o.emotion, "neutral, happiness, anger, sadness, contempt, surprise, fear, disgust")
      ->capture_default_str();
  app.add_option("--speaker", o.speaker, "speaker id of the model (the synthetic corpus has 1 and 2)")->capture_default_str();
  app.add_option("--model", o.model, "a train-gen run folder")->capture_default_str();
  app.add_option("--voice", o.voice, "espeak-ng voice")->capture_default_str();
  app.add_option("--cfg", o.cfg, "guidance scale")->capture_default_str();
  app.add_option("--seed", o.seed, "noise seed")->capture_default_str();
  app.add_option("--width", o.width, "video width")->capture_default_str();
  app.add_option("--height", o.height, "video height")->capture_default_str();
  app.add_option("--out", o.out, "output folder")->capture_default_str();
  app.add_option("--report", o.report, "JSON report (default <out>/report.json)");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-demo", [&] { return run(o); });
}
