// socialhumanoid-retarget: SMPL-X motion (BEAT2 npz, or this toolkit's own output) -> robot
// references at 50 Hz, GMR's method (docs/retargeting.md).
//
//   socialhumanoid retarget IN... --robot g1 --out DIR [--report r.json] [--smplx model.npz]
//                           [--chunk 128] [--config file.json] [--set key=value]...
//
// IN: npz files or folders of them (BEAT2 layout or flat). Per clip, DIR gets <id>.npz
// (fps, root_pos, root_rot wxyz, dof_pos, dof_vel in hardware order, joint_names,
// hardware_to_isaaclab) and <id>.csv; DIR also gets joint_map.json (hardware <-> IsaacLab) and
// retarget_config.json (the resolved config). Every input is read and checked, and every clip
// retargeted, before anything is written: a bad input leaves DIR untouched.
// Exit codes: 0 done; 1 bad input or a failure (message "<file>: <problem>"); 2 usage error.
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/io/config.h"
#include "sh/retarget/collision.h"
#include "sh/retarget/config.h"
#include "sh/retarget/output.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/load.h"

namespace {

namespace fs = std::filesystem;
constexpr const char* kTool = "socialhumanoid-retarget";

struct Options {
  std::vector<std::string> inputs;
  std::string robot = "g1", out, report, smplx, config;
  std::vector<std::string> sets;
  int chunk = 128;
  bool flat_hand_mean = false;
  bool no_collision = false;
};

std::vector<fs::path> collect(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const std::string& in : inputs) {
    const fs::path p(in);
    if (!fs::exists(p)) throw sh::Error(in, "no such file or folder");
    if (fs::is_directory(p)) {
      const sh::datasets::Beat2Folder folder = sh::datasets::scan_beat2(p);
      std::size_t n = 0;
      for (const auto& c : folder.clips) {
        if (c.motion.empty()) continue;
        files.push_back(c.motion);
        ++n;
      }
      if (n == 0) throw sh::Error(in, "folder holds no motion npz files");
    } else {
      if (p.extension() != ".npz") throw sh::Error(in, "not an npz file (expected SMPL-X motion, BEAT2 layout)");
      files.push_back(p);
    }
  }
  return files;
}

int run(const Options& o) {
  sh::Report report("retarget");
  const auto t_start = std::chrono::steady_clock::now();
  if (o.chunk < 0) throw sh::Error("--chunk", "must be >= 0 (0: the whole clip at once)");
  const sh::retarget::RetargetConfig config = sh::retarget::load_config(o.config, o.sets);
  const sh::robot::RobotModel model = sh::robot::load_robot(o.robot);
  sh::body::SmplxOptions body_options;
  body_options.flat_hand_mean = o.flat_hand_mean;
  const sh::body::BodyModel body = sh::body::load_body(o.smplx, body_options);

  // 1. Read and check every input first.
  const std::vector<fs::path> files = collect(o.inputs);
  std::vector<sh::motion::Clip> clips;
  std::set<std::string> ids;
  int64_t total_frames = 0;
  for (const fs::path& f : files) {
    sh::motion::Clip c = sh::datasets::read_beat2_npz(f);
    if (!ids.insert(c.id).second) throw sh::Error(f.string(), "a second clip named '" + c.id + "' (outputs would collide)");
    total_frames += c.frames();
    clips.push_back(std::move(c));
  }

  // 2. Retarget everything in memory.
  std::unique_ptr<sh::retarget::SelfCollision> collision;
  if (!o.no_collision) collision = std::make_unique<sh::retarget::SelfCollision>(model);
  std::vector<sh::retarget::ClipResult> results;
  nlohmann::json clip_reports = nlohmann::json::array();
  sh::Progress progress("retarget", total_frames);
  int64_t done = 0;
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const sh::motion::Clip& c = clips[i];
    sh::retarget::ClipResult r;
    try {
      r = sh::retarget::retarget_clip(model, body, c.betas, c.poses, c.trans, c.fps, config, o.chunk,
                                      [&](int n) { progress.update(done + n, c.id); });
    } catch (const std::invalid_argument& e) {
      throw sh::Error(files[i].string(), e.what());
    }
    done += c.frames();
    nlohmann::json m = sh::retarget::clip_metrics(model, config, r, collision.get());
    m["id"] = c.id;
    m["input"] = files[i].string();
    m["npz"] = (fs::path(o.out) / (c.id + ".npz")).string();
    m["csv"] = (fs::path(o.out) / (c.id + ".csv")).string();
    clip_reports.push_back(m);
    results.push_back(std::move(r));
  }
  progress.finish();

  // 3. Write.
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const fs::path npz = fs::path(o.out) / (clips[i].id + ".npz");
    const fs::path csv = fs::path(o.out) / (clips[i].id + ".csv");
    sh::retarget::write_motion_npz(npz, results[i].motion, model);
    sh::retarget::write_motion_csv(csv, results[i].motion, model);
    report.outputs()["clips"].push_back({{"npz", npz.string()}, {"csv", csv.string()}});
  }
  const fs::path map_path = fs::path(o.out) / "joint_map.json";
  const fs::path cfg_path = fs::path(o.out) / "retarget_config.json";
  sh::io::write_json(map_path, sh::retarget::joint_map_json(model));
  sh::io::write_json(cfg_path, config.json);
  report.outputs()["joint_map"] = map_path.string();
  report.outputs()["config"] = cfg_path.string();

  for (std::size_t i = 0; i < clips.size(); ++i) {
    const nlohmann::json& m = clip_reports[i];
    std::printf("%s: %d frames at %g fps -> %d frames at %g Hz; position error mean %.1f cm (tracked bodies), "
                "IK %.1f solves/frame, %.0f frames/s; lowest foot %.3f m; joint-limit margin %.3f rad; "
                "velocity <= %.2f of limit",
                m["id"].get<std::string>().c_str(), m["input_frames"].get<int>(),
                clips[i].fps, m["output_frames"].get<int>(), m["output_fps"].get<double>(),
                100 * m["pos_error_mean_m"].get<double>(), m["ik_solves_mean"].get<double>(),
                m["frames_per_second"].get<double>(), m["lowest_foot_height_m"].get<double>(),
                m["joint_limit_margin_min_rad"].get<double>(), m["max_velocity_ratio"].get<double>());
    if (m.contains("self_collision_frames")) std::printf("; self-collision in %d frames", m["self_collision_frames"].get<int>());
    std::printf("\n");
  }
  std::printf("wrote %zu clip(s) to %s\n", clips.size(), o.out.c_str());

  report.inputs()["files"] = nlohmann::json::array();
  for (const fs::path& f : files) report.inputs()["files"].push_back(f.string());
  report.inputs()["robot"] = o.robot;
  report.inputs()["robot_source"] = model.source;
  report.inputs()["body"] = body.name;
  report.config() = config.json;
  report.config()["chunk"] = o.chunk;
  report.doc()["clips"] = clip_reports;
  report.metrics()["clips"] = static_cast<int>(clips.size());
  report.metrics()["input_frames"] = total_frames;
  double secs = 0;
  for (const auto& r : results) secs += r.seconds;
  report.metrics()["retarget_seconds"] = secs;
  report.metrics()["frames_per_second"] = secs > 0 ? total_frames / secs : 0.0;
  report.add_timing("total", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  report.doc()["machine"] = sh::machine_summary();
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Retarget SMPL-X motion to a robot (GMR's method): 50 Hz references, npz and CSV"};
  Options o;
  app.add_option("inputs", o.inputs, "motion npz files or folders of them")->required();
  app.add_option("--robot", o.robot, "robot: g1 (built-in) or a .urdf / .xml MJCF file")->capture_default_str();
  app.add_option("--out", o.out, "output folder")->required();
  app.add_option("--report", o.report, "JSON report");
  app.add_option("--smplx", o.smplx, "SMPL-X model npz (default: the built-in stand-in body)");
  app.add_flag("--flat-hand-mean", o.flat_hand_mean, "hand poses are absolute (no MANO mean added)");
  app.add_option("--chunk", o.chunk, "frames per chunk fed to the online retargeter (0: whole clip)")->capture_default_str();
  app.add_option("--config", o.config, "retarget config (JSON or YAML) merged over the built-in default");
  app.add_option("--set", o.sets, "config override key.sub=value (repeatable)");
  app.add_flag("--no-collision", o.no_collision, "skip the self-collision check");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help or the usage error
    return code == 0 ? 0 : 2;
  }
  return sh::run_tool(kTool, [&] { return run(o); });
}
