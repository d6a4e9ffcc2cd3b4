// socialhumanoid demo: the main job on the built-in defaults.
//
// Today it runs the stages that exist, on real data: a BEAT2 clip (the shared sample when
// present, or --motion) and its speech are read and validated, packed into the 333-d frame and
// normalised, unpacked again (the round-trip error is measured), resampled from 30 to 50 Hz (the
// robot's reference rate) and put through forward kinematics of the body model; every stage's
// time and result goes into the report. Later stages (generation, retargeting, rendering) join
// here as they land.
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/io/config.h"
#include "sh/io/norm_stats.h"
#include "sh/io/npy.h"
#include "sh/io/wav.h"
#include "sh/motion/frame333.h"
#include "sh/motion/normalize.h"
#include "sh/motion/resample.h"
#include "sh/motion/rotation.h"

namespace fs = std::filesystem;
using sh::motion::RowMatrixXd;

namespace {

nlohmann::json defaults() {
  const std::string shared = sh::shared_dir();
  const std::string sample = shared.empty() ? "" : shared + "/data/beat2-sample/2_scott_0_1_1";
  return {
      {"motion", sample.empty() ? "" : sample + ".npz"},
      {"audio", sample.empty() ? "" : sample + ".wav"},
      {"body", ""},
      {"robot_fps", 50.0},
      {"out", "out/demo"},
  };
}

double max_rotation_error(const RowMatrixXd& a, const RowMatrixXd& b) {
  const RowMatrixXd ma = sh::motion::axis_angle_to_matrix(a);
  const RowMatrixXd mb = sh::motion::axis_angle_to_matrix(b);
  return (ma - mb).cwiseAbs().maxCoeff();
}

int run(const nlohmann::json& cfg, const std::string& report_path) {
  sh::init_process();
  sh::Report report("demo");
  report.config() = cfg;
  const fs::path out = cfg.at("out").get<std::string>();
  const std::string motion_path = cfg.at("motion").get<std::string>();
  if (motion_path.empty()) {
    throw sh::Error("motion", "no clip given and the shared BEAT2 sample is absent: pass --motion FILE.npz");
  }

  sh::motion::Clip clip;
  {
    sh::ScopedTimer t(report, "read_motion");
    clip = sh::datasets::read_beat2_npz(motion_path);
  }
  report.inputs()["motion"] = motion_path;
  report.metrics()["frames"] = clip.frames();
  report.metrics()["fps"] = clip.fps;
  report.metrics()["seconds"] = clip.duration_s();
  report.metrics()["speaker"] = clip.speaker_name;
  report.metrics()["emotion"] = sh::motion::emotion_name(clip.emotion);
  std::printf("motion   %s: %d frames at %g fps (%.1f s), speaker %s, emotion %s\n", motion_path.c_str(),
              clip.frames(), clip.fps, clip.duration_s(), clip.speaker_name.c_str(),
              sh::motion::emotion_name(clip.emotion));

  const std::string audio_path = cfg.at("audio").get<std::string>();
  if (!audio_path.empty()) {
    sh::ScopedTimer t(report, "read_audio");
    const sh::io::Audio audio = sh::io::read_wav_16k(audio_path);
    report.inputs()["audio"] = audio_path;
    report.metrics()["audio_seconds"] = audio.duration_s();
    std::printf("audio    %s: %.2f s at %d Hz (motion differs by %+.2f s)\n", audio_path.c_str(),
                audio.duration_s(), audio.sample_rate, audio.duration_s() - clip.duration_s());
  }

  RowMatrixXd frames;
  sh::motion::NormStats stats;
  {
    sh::ScopedTimer t(report, "encode_333");
    frames = sh::motion::encode_frames(clip.poses, clip.trans);
    stats = sh::motion::compute_norm_stats(frames);
  }
  const RowMatrixXd normalized = sh::motion::normalize(frames, stats);
  sh::motion::DecodedFrames back;
  {
    sh::ScopedTimer t(report, "decode_333");
    back = sh::motion::decode_frames(sh::motion::denormalize(normalized, stats),
                                     {clip.trans(0, 0), clip.trans(0, 2)});
  }
  const double rot_err = max_rotation_error(clip.poses, back.poses);
  const double trans_err = (clip.trans - back.trans).cwiseAbs().maxCoeff();
  report.metrics()["roundtrip_333_max_matrix_error"] = rot_err;
  report.metrics()["roundtrip_333_max_trans_error_m"] = trans_err;
  std::printf("333-d    round trip: rotation matrices within %.2e, translation within %.2e m\n", rot_err,
              trans_err);

  const double robot_fps = cfg.at("robot_fps").get<double>();
  sh::motion::Clip at_robot_rate = clip;
  {
    sh::ScopedTimer t(report, "resample");
    at_robot_rate.poses = sh::motion::resample_axis_angle(clip.poses, clip.fps, robot_fps);
    at_robot_rate.trans = sh::motion::resample_linear(clip.trans, clip.fps, robot_fps);
    at_robot_rate.expressions = RowMatrixXd();
    at_robot_rate.fps = robot_fps;
  }

  const std::string body_path = cfg.at("body").get<std::string>();
  const sh::body::BodyModel model = sh::body::load_body(body_path);
  RowMatrixXd joints;
  {
    sh::ScopedTimer t(report, "fk");
    joints = sh::body::joint_positions(model, clip.betas, at_robot_rate.poses, at_robot_rate.trans);
  }
  report.inputs()["body"] = model.name;
  double min_y = 1e9, max_y = -1e9;
  for (int j = 0; j < sh::motion::kNumJoints; ++j) {
    min_y = std::min(min_y, joints.col(3 * j + 1).minCoeff());
    max_y = std::max(max_y, joints.col(3 * j + 1).maxCoeff());
  }
  report.metrics()["joint_height_range_m"] = {min_y, max_y};
  std::printf("FK       %d frames at %g Hz through %s: joints span heights %.2f..%.2f m\n",
              at_robot_rate.frames(), robot_fps, model.name.c_str(), min_y, max_y);

  {
    sh::ScopedTimer t(report, "write");
    fs::create_directories(out);
    sh::io::NpzMembers f;
    f["frames"] = sh::io::make_array(normalized, sh::io::DType::kF4);
    f["origin_xz"] = sh::io::make_vector({clip.trans(0, 0), clip.trans(0, 2)}, sh::io::DType::kF8);
    f["fps"] = sh::io::make_scalar(clip.fps, sh::io::DType::kF8);
    f["normalized"] = sh::io::make_scalar(1, sh::io::DType::kBool);
    sh::io::write_npz(out / "frames_333.npz", f);
    sh::io::save_norm_stats(out / "norm_stats.npz", stats);
    sh::datasets::write_beat2_npz(out / "motion_50hz.npz", at_robot_rate);
    sh::io::NpzMembers j;
    j["joints"] = sh::io::make_array(std::vector<double>(joints.data(), joints.data() + joints.size()),
                                     {joints.rows(), sh::motion::kNumJoints, 3}, sh::io::DType::kF4);
    j["fps"] = sh::io::make_scalar(robot_fps, sh::io::DType::kF8);
    sh::io::write_npz(out / "joints_50hz.npz", j);
    sh::io::write_json(out / "config.json", cfg);
  }
  for (const char* name : {"frames_333.npz", "norm_stats.npz", "motion_50hz.npz", "joints_50hz.npz", "config.json"}) {
    report.outputs()[name] = (out / name).string();
  }
  const fs::path report_file = report_path.empty() ? out / "report.json" : fs::path(report_path);
  report.outputs()["report"] = report_file.string();
  report.write(report_file);
  std::printf("\nwrote %s/{frames_333,norm_stats,motion_50hz,joints_50hz}.npz, config.json\nreport %s\n",
              out.c_str(), report_file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The main job on the built-in defaults (see README)"};
  std::string config_path, report_path, motion, audio, body, out;
  std::vector<std::string> sets;
  app.add_option("--config", config_path, "YAML or JSON config (flags override it)");
  app.add_option("--motion", motion, "BEAT2 npz (default: the shared BEAT2 sample)");
  app.add_option("--audio", audio, "its speech wav (default: the sample's)");
  app.add_option("--body", body, "SMPL-X model npz (default: the built-in stand-in)");
  app.add_option("--out", out, "output folder (default out/demo)");
  app.add_option("--set", sets, "override a config value: key=value");
  app.add_option("--report", report_path, "JSON report (default <out>/report.json)");
  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-demo", [&] {
    nlohmann::json cfg = defaults();
    if (!config_path.empty()) cfg = sh::io::resolve_config(cfg, config_path, {});
    if (!motion.empty()) {
      cfg["motion"] = motion;
      if (audio.empty()) cfg["audio"] = "";  // the sample's audio belongs to the sample only
    }
    if (!audio.empty()) cfg["audio"] = audio;
    if (!body.empty()) cfg["body"] = body;
    if (!out.empty()) cfg["out"] = out;
    sh::io::apply_overrides(cfg, sets);
    return run(cfg, report_path);
  });
}
