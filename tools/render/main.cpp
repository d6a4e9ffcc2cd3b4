// socialhumanoid-render: videos and frames of human and robot motion, exports, plots
// (docs/rendering.md).
//
//   socialhumanoid render --motion a.npz [--robot g1.npz] [--audio a.wav] --out v.mp4
//   socialhumanoid render --motion a.npz --motion b.npz --label GT --label ours --out grid.mp4
//   socialhumanoid render --motion a.npz --robot g1.npz --out frame.png --time 2.5
//   socialhumanoid render export --motion a.npz [--bvh a.bvh] [--glb a.glb] [--robot g1.npz --csv g1.csv]
//   socialhumanoid render plot --training runs/rvq/scalars.csv --out curves.png
//   socialhumanoid render plot --csv sweep.csv --x cfg_scale --y fgd [--y bc] --out fgd.svg
//
// Every input is read and checked before anything is rendered; outputs are written under a
// temporary name and renamed when complete. Exit codes: 0 done; 1 bad input or a failure
// ("<file>: <problem>"); 2 usage error.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"
#include "sh/render/export.h"
#include "sh/render/plot.h"
#include "sh/render/video.h"
#include "sh/robot/load.h"

namespace {

namespace fs = std::filesystem;
namespace render = sh::render;
constexpr const char* kTool = "socialhumanoid-render";

void require_out_folder(const std::string& out) {
  if (out.empty()) return;
  if (!fs::is_directory(fs::absolute(out).parent_path())) throw sh::Error(out, "the output's folder does not exist");
}

// --------------------------------------------------------------------------------------------
// video / frame

struct VideoOpts {
  std::vector<std::string> motions, robots, labels;
  std::string audio, out, report, body, robot_model = "g1", robot_meshes, view = "front", style = "mesh";
  int width = 1280, height = 720, crf = 20;
  double fps = 30.0, time = 0.0, duration = 0.0;
  std::string preset = "veryfast", grid;
  bool no_shadows = false, no_floor = false, no_time_code = false, flat_hand_mean = false;
};

// "--grid COLSxROWS" for `cells` cells: the columns (0 when not given).
int parse_grid(const std::string& grid, size_t cells) {
  if (grid.empty()) return 0;
  int cols = 0, rows = 0;
  char x = 0, extra = 0;
  if (std::sscanf(grid.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 || (x != 'x' && x != 'X') || cols < 1 ||
      rows < 1)
    throw sh::Error("--grid", "'" + grid + "' is not COLSxROWS (e.g. 4x2)");
  if (static_cast<size_t>(cols) * static_cast<size_t>(rows) < cells)
    throw sh::Error("--grid", grid + " holds " + std::to_string(cols * rows) + " cells, not the " +
                                  std::to_string(cells) + " given");
  return cols;
}

int run_video(const VideoOpts& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.out.empty()) throw sh::Error("--out", "required (an .mp4 video or a .png frame)");
  const std::string ext = fs::path(o.out).extension().string();
  const bool png = ext == ".png";
  if (!png && ext != ".mp4") throw sh::Error(o.out, "--out must name an .mp4 video or a .png frame");
  require_out_folder(o.out);
  require_out_folder(o.report);
  if (o.motions.empty() && o.robots.empty()) throw sh::Error("--motion", "give at least one --motion or --robot");
  if (!o.motions.empty() && !o.robots.empty() && o.motions.size() != o.robots.size())
    throw sh::Error("--robot", "give one --robot per --motion (" + std::to_string(o.motions.size()) + " motions, " +
                                   std::to_string(o.robots.size()) + " robots)");
  const size_t n = std::max(o.motions.size(), o.robots.size());
  if (!o.labels.empty() && o.labels.size() != n)
    throw sh::Error("--label", "give one --label per cell (" + std::to_string(n) + " cells, " +
                                   std::to_string(o.labels.size()) + " labels)");
  if (o.width <= 0 || o.height <= 0 || o.width % 2 || o.height % 2)
    throw sh::Error("--width/--height", "must be positive and even");
  if (!(o.fps > 0)) throw sh::Error("--fps", "must be > 0");
  if (!(o.duration >= 0)) throw sh::Error("--duration", "must be >= 0 s");
  if (!o.audio.empty() && png) throw sh::Error("--audio", "a .png frame has no audio");
  render::View view;
  render::HumanStyle style;
  try {
    view = render::parse_view(o.view);
    style = render::parse_human_style(o.style);
  } catch (const std::invalid_argument& e) {
    throw sh::Error("--view/--style", e.what());
  }

  // Inputs, all read before anything is rendered.
  std::vector<sh::motion::Clip> clips;
  for (const auto& m : o.motions) clips.push_back(sh::datasets::read_beat2_npz(m));
  sh::body::SmplxOptions body_options;
  body_options.flat_hand_mean = o.flat_hand_mean;
  const sh::body::BodyModel body = sh::body::load_body(o.body, body_options);
  const sh::robot::RobotModel robot = sh::robot::load_robot(o.robot_model);
  std::vector<sh::retarget::RobotMotion> motions;
  for (const auto& r : o.robots) motions.push_back(render::read_robot_npz(r, robot));
  if (!o.audio.empty()) sh::io::probe_wav(o.audio);  // sh::Error naming the file if it is not a WAV

  const render::HumanFigure human = render::make_human_figure(body, style);
  const render::RobotFigure robot_fig = render::make_robot_figure(robot, o.robot_meshes);
  std::vector<render::Cell> cells(n);
  for (size_t i = 0; i < n; ++i) {
    if (!clips.empty()) cells[i].human = &clips[i];
    if (!motions.empty()) cells[i].robot = &motions[i];
    if (!o.labels.empty()) cells[i].label = o.labels[i];
    else if (n > 1) cells[i].label = !clips.empty() ? clips[i].id : fs::path(o.robots[i]).stem().string();
  }
  render::FrameOptions fo;
  fo.width = o.width;
  fo.height = o.height;
  fo.view = view;
  fo.fps = o.fps;
  fo.shadows = !o.no_shadows;
  fo.floor = !o.no_floor;
  fo.time_code = !o.no_time_code;
  fo.max_duration_s = o.duration;
  fo.grid_cols = parse_grid(o.grid, n);
  render::Compositor compositor(human, robot_fig, cells, fo);

  sh::Report report("render");
  report.inputs()["motions"] = o.motions;
  report.inputs()["robots"] = o.robots;
  report.inputs()["audio"] = o.audio;
  report.inputs()["body"] = body.name;
  report.inputs()["robot_model"] = robot.source;
  report.config()["width"] = o.width;
  report.config()["height"] = o.height;
  report.config()["fps"] = o.fps;
  report.config()["view"] = render::view_name(view);
  report.config()["human_style"] = human.style == render::HumanStyle::kMesh ? "mesh" : "skeleton";
  report.config()["robot_geometry"] = robot_fig.source;
  report.config()["robot_triangles"] = robot_fig.triangles;
  report.config()["shadows"] = fo.shadows;
  report.config()["labels"] = o.labels;
  report.metrics()["renderer"] = compositor.renderer().info();

  if (png) {
    const int k = static_cast<int>(std::lround(o.time * o.fps));
    const auto r0 = std::chrono::steady_clock::now();
    const render::Image& frame = compositor.render(k);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    render::write_image(o.out, frame);
    report.outputs()["frame"] = o.out;
    report.metrics()["frame_index"] = std::min(k, compositor.frames() - 1);
    report.add_timing("render_frame", dt);
    std::printf("wrote %s: frame %d of %d at %d x %d (%.0f ms)\n", o.out.c_str(), std::min(k, compositor.frames() - 1) + 1,
                compositor.frames(), o.width, o.height, dt * 1e3);
  } else {
    render::EncoderOptions enc;
    enc.audio = o.audio;
    enc.crf = o.crf;
    enc.preset = o.preset;
    sh::Progress progress("render", compositor.frames());
    const render::VideoStats s = render::render_video(compositor, o.out, enc, [&](int done, int, double fps) {
      char status[48];
      std::snprintf(status, sizeof status, "%.1f frames/s", fps);
      progress.update(done, status);
    });
    char status[64];
    std::snprintf(status, sizeof status, "%.1f frames/s", s.frames_per_s);
    progress.finish(status);
    report.outputs()["video"] = o.out;
    report.metrics()["frames"] = s.frames;
    report.metrics()["duration_s"] = s.duration_s;
    report.metrics()["frames_per_s"] = s.frames_per_s;
    report.metrics()["render_frames_per_s"] = s.render_s > 0 ? s.frames / s.render_s : 0.0;
    report.metrics()["audio"] = s.audio;
    report.add_timing("video", s.wall_s);
    report.add_timing("render", s.render_s);
    std::printf("wrote %s: %d frames (%.2f s) at %d x %d%s in %.1f s: %.1f frames/s (rendering alone %.1f frames/s)\n",
                o.out.c_str(), s.frames, s.duration_s, o.width, o.height, s.audio ? " with audio" : "", s.wall_s,
                s.frames_per_s, s.render_s > 0 ? s.frames / s.render_s : 0.0);
  }
  report.add_timing("total", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  report.doc()["machine"] = sh::machine_summary();
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

// --------------------------------------------------------------------------------------------
// export

struct ExportOpts {
  std::string motion, bvh, glb, robot, csv, body, robot_model = "g1", report;
  double bvh_scale = 1.0;
  bool flat_hand_mean = false;
};

int run_export(const ExportOpts& o) {
  if (o.bvh.empty() && o.glb.empty() && o.csv.empty()) throw sh::Error("export", "nothing to write: give --bvh, --glb or --csv");
  if ((!o.bvh.empty() || !o.glb.empty()) && o.motion.empty()) throw sh::Error("--motion", "--bvh and --glb need --motion");
  if (!o.csv.empty() && o.robot.empty()) throw sh::Error("--robot", "--csv needs --robot (the retargeted npz)");
  for (const auto* p : {&o.bvh, &o.glb, &o.csv, &o.report}) require_out_folder(*p);
  if (!o.bvh.empty() && fs::path(o.bvh).extension() != ".bvh") throw sh::Error(o.bvh, "--bvh must name a .bvh file");
  if (!o.glb.empty() && fs::path(o.glb).extension() != ".glb") throw sh::Error(o.glb, "--glb must name a .glb file");
  sh::Report report("render export");
  if (!o.motion.empty()) {
    const sh::motion::Clip clip = sh::datasets::read_beat2_npz(o.motion);
    sh::body::SmplxOptions body_options;
    body_options.flat_hand_mean = o.flat_hand_mean;
    const sh::body::BodyModel body = sh::body::load_body(o.body, body_options);
    report.inputs()["motion"] = o.motion;
    report.inputs()["body"] = body.name;
    if (!o.bvh.empty()) {
      render::BvhOptions bo;
      bo.scale = o.bvh_scale;
      render::write_bvh(o.bvh, clip, body, bo);
      report.outputs()["bvh"] = o.bvh;
      std::printf("wrote %s: %d frames at %g fps, 55 joints\n", o.bvh.c_str(), clip.frames(), clip.fps);
    }
    if (!o.glb.empty()) {
      render::write_glb(o.glb, clip, body);
      report.outputs()["glb"] = o.glb;
      std::printf("wrote %s: %d frames at %g fps, 55 joints (skeleton only)\n", o.glb.c_str(), clip.frames(), clip.fps);
    }
  }
  if (!o.csv.empty()) {
    const sh::robot::RobotModel robot = sh::robot::load_robot(o.robot_model);
    const sh::retarget::RobotMotion m = render::read_robot_npz(o.robot, robot);
    render::write_robot_csv(o.csv, m, robot);
    report.inputs()["robot"] = o.robot;
    report.outputs()["csv"] = o.csv;
    std::printf("wrote %s: %d frames at %g fps, %d joints\n", o.csv.c_str(), m.size(), m.fps, robot.nq());
  }
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

// --------------------------------------------------------------------------------------------
// plot

struct PlotOpts {
  std::string training, csv, x, out, title, xlabel, ylabel, report;
  std::vector<std::string> y;
  bool log_y = false;
  int width = 960, height = 600;
};

int run_plot(const PlotOpts& o) {
  if (o.out.empty()) throw sh::Error("--out", "required (.png or .svg)");
  require_out_folder(o.out);
  if (o.training.empty() == o.csv.empty()) throw sh::Error("plot", "give exactly one of --training FILE or --csv FILE");
  render::PlotOptions po;
  po.title = o.title;
  po.xlabel = o.xlabel;
  po.ylabel = o.ylabel;
  po.log_y = o.log_y;
  po.width = o.width;
  po.height = o.height;
  if (!o.training.empty()) {
    render::plot_training_curves(o.training, o.out, po);
  } else {
    if (o.x.empty() || o.y.empty()) throw sh::Error("--x/--y", "--csv needs --x COLUMN and at least one --y COLUMN");
    render::plot_csv(o.csv, o.x, o.y, po, o.out);
  }
  std::printf("wrote %s\n", o.out.c_str());
  if (!o.report.empty()) {
    sh::Report report("render plot");
    report.inputs()["csv"] = o.training.empty() ? o.csv : o.training;
    report.outputs()["plot"] = o.out;
    report.write(o.report);
  }
  return 0;
}

int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string sub = argc > 1 ? argv[1] : "";
  if (sub == "export") {
    CLI::App app{"Export motion: BVH and GLB skeleton animation of a human clip (never the SMPL-X mesh), robot CSV"};
    ExportOpts o;
    app.add_option("--motion", o.motion, "human motion (BEAT2 npz)");
    app.add_option("--bvh", o.bvh, "write a BVH file");
    app.add_option("--bvh-scale", o.bvh_scale, "BVH units per metre (1: metres, 100: centimetres)")->capture_default_str();
    app.add_option("--glb", o.glb, "write a binary glTF 2 skeleton animation");
    app.add_option("--robot", o.robot, "robot motion npz (socialhumanoid retarget output)");
    app.add_option("--csv", o.csv, "write the robot motion as CSV");
    app.add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in) for the skeleton's offsets");
    app.add_flag("--flat-hand-mean", o.flat_hand_mean, "hand poses are absolute (no MANO mean hand added)");
    app.add_option("--robot-model", o.robot_model, "g1 or an MJCF / URDF file")->capture_default_str();
    app.add_option("--report", o.report, "JSON report");
    const int rc = parse(app, argc - 1, argv + 1);
    if (rc >= 0) return rc;
    return sh::run_tool(kTool, [&] { return run_export(o); });
  }
  if (sub == "plot") {
    CLI::App app{"Plots through gnuplot: training curves (train-rvq's scalars.csv) or x/y sweeps from a CSV"};
    PlotOpts o;
    app.add_option("--training", o.training, "scalars.csv written by socialhumanoid train-rvq");
    app.add_option("--csv", o.csv, "a CSV with a header row (an evaluation sweep)");
    app.add_option("--x", o.x, "x column of --csv");
    app.add_option("--y", o.y, "y column(s) of --csv (repeat for several series)");
    app.add_option("--out", o.out, "output .png or .svg");
    app.add_option("--title", o.title, "title");
    app.add_option("--xlabel", o.xlabel, "x axis label (default: the x column)");
    app.add_option("--ylabel", o.ylabel, "y axis label");
    app.add_flag("--log-y", o.log_y, "logarithmic y axis (--csv plots)");
    app.add_option("--width", o.width, "pixels (PNG) or points (SVG)")->capture_default_str();
    app.add_option("--height", o.height, "pixels (PNG) or points (SVG)")->capture_default_str();
    app.add_option("--report", o.report, "JSON report");
    const int rc = parse(app, argc - 1, argv + 1);
    if (rc >= 0) return rc;
    return sh::run_tool(kTool, [&] { return run_plot(o); });
  }
  CLI::App app{
      "Render human and robot motion off-screen (OSMesa) into an H.264 MP4 with the speech, or one frame into a PNG.\n"
      "Subcommands: `render export ...` (BVH, GLB, robot CSV), `render plot ...` (gnuplot); see --help of each."};
  VideoOpts o;
  app.add_option("--motion", o.motions, "human motion, BEAT2 npz (repeat for a grid of cells)");
  app.add_option("--robot", o.robots, "robot motion npz from socialhumanoid retarget (one per --motion, or alone)");
  app.add_option("--label", o.labels, "label per cell (default: the clip ids when there are several)");
  app.add_option("--audio", o.audio, "speech WAV muxed into the video as AAC");
  app.add_option("--out", o.out, "output .mp4 (video) or .png (one frame at --time)");
  app.add_option("--time", o.time, "time of the frame for a .png output [s]")->capture_default_str();
  app.add_option("--grid", o.grid, "cells as COLSxROWS, e.g. 4x2 (default: one row up to 4, then a square grid)");
  app.add_option("--duration", o.duration, "stop the video after this many seconds (0: the whole motion)");
  app.add_option("--width", o.width, "frame width (even)")->capture_default_str();
  app.add_option("--height", o.height, "frame height (even)")->capture_default_str();
  app.add_option("--fps", o.fps, "video frame rate")->capture_default_str();
  app.add_option("--view", o.view, "camera: front or three-quarter")->capture_default_str();
  app.add_option("--style", o.style, "human: mesh (skinned) or skeleton (capsules)")->capture_default_str();
  app.add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in)");
  app.add_flag("--flat-hand-mean", o.flat_hand_mean, "hand poses are absolute (no MANO mean hand added)");
  app.add_option("--robot-model", o.robot_model, "g1 (built-in, capsules) or the official MJCF / URDF (meshes)")
      ->capture_default_str();
  app.add_option("--robot-meshes", o.robot_meshes, "folder of the G1's STL meshes (to draw the built-in model with them)");
  app.add_flag("--no-shadows", o.no_shadows, "no shadows on the floor");
  app.add_flag("--no-floor", o.no_floor, "no floor (plain background)");
  app.add_flag("--no-time-code", o.no_time_code, "no time code");
  app.add_option("--crf", o.crf, "x264 quality (lower is better)")->capture_default_str();
  app.add_option("--preset", o.preset, "x264 preset")->capture_default_str();
  app.add_option("--report", o.report, "JSON report");
  const int rc = parse(app, argc, argv);
  if (rc >= 0) return rc;
  return sh::run_tool(kTool, [&] { return run_video(o); });
}
