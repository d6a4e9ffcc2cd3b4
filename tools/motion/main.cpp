// socialhumanoid motion: work on SMPL-X motion files (BEAT2 npz).
//   fk        joint positions through a body model (the stand-in, or --body SMPLX_*.npz)
//   encode    axis-angle + translation -> the 333-d frame (optionally normalised)
//   decode    the 333-d frame -> a BEAT2 npz
//   resample  change the frame rate (slerp rotations, lerp translation)
//   stats     how clips move (speeds, diversity, holds, strokes), per emotion: to compare a
//             corpus with real capture
#include <cstdio>
#include <map>

#include <CLI/CLI.hpp>

#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/io/norm_stats.h"
#include "sh/io/npy.h"
#include "sh/motion/frame333.h"
#include "sh/motion/normalize.h"
#include "sh/motion/resample.h"
#include "sh/motion/rotation.h"
#include "sh/synthetic/measure.h"

namespace {

using sh::motion::RowMatrixXd;

struct Options {
  std::string motion, body, out, report, stats, frames, dir, split;
  std::vector<std::string> motions;
  bool flat_hand_mean = false;
  double fps = 50.0;
  double window_s = 0.0;
};

int run_fk(const Options& o) {
  sh::Report report("motion fk");
  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(o.motion);
  sh::body::SmplxOptions body_options;
  body_options.flat_hand_mean = o.flat_hand_mean;
  const sh::body::BodyModel model = sh::body::load_body(o.body, body_options);
  RowMatrixXd joints;
  {
    sh::ScopedTimer timer(report, "fk");
    joints = sh::body::joint_positions(model, clip.betas, clip.poses, clip.trans);
  }
  sh::io::NpzMembers out;
  out["joints"] = sh::io::make_array(
      std::vector<double>(joints.data(), joints.data() + joints.size()),
      {joints.rows(), sh::motion::kNumJoints, 3}, sh::io::DType::kF4);
  out["fps"] = sh::io::make_scalar(clip.fps, sh::io::DType::kF8);
  out["body"] = sh::io::make_string(model.name);
  sh::io::write_npz(o.out, out);
  const double fk_s = report.doc()["timings_s"]["fk"].get<double>();
  std::printf("%s: %d frames (%.1f s at %g fps) through %s -> %s (%.1f us/frame)\n", o.motion.c_str(),
              clip.frames(), clip.duration_s(), clip.fps, model.name.c_str(), o.out.c_str(),
              1e6 * fk_s / std::max(1, clip.frames()));
  report.inputs()["motion"] = o.motion;
  report.inputs()["body"] = model.name;
  report.outputs()["joints"] = o.out;
  report.metrics()["frames"] = clip.frames();
  report.metrics()["fps"] = clip.fps;
  report.metrics()["fk_us_per_frame"] = 1e6 * fk_s / std::max(1, clip.frames());
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

int run_encode(const Options& o) {
  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(o.motion);
  RowMatrixXd frames = sh::motion::encode_frames(clip.poses, clip.trans);
  if (!o.stats.empty()) frames = sh::motion::normalize(frames, sh::io::load_norm_stats(o.stats));
  sh::io::NpzMembers out;
  out["frames"] = sh::io::make_array(frames, sh::io::DType::kF4);
  out["origin_xz"] = sh::io::make_vector({clip.trans(0, 0), clip.trans(0, 2)}, sh::io::DType::kF8);
  out["fps"] = sh::io::make_scalar(clip.fps, sh::io::DType::kF8);
  out["normalized"] = sh::io::make_scalar(o.stats.empty() ? 0 : 1, sh::io::DType::kBool);
  sh::io::write_npz(o.out, out);
  std::printf("%s: %d frames -> %s (T x %d)\n", o.motion.c_str(), clip.frames(), o.out.c_str(),
              sh::motion::kFrameDims);
  return 0;
}

int run_decode(const Options& o) {
  const sh::io::NpzFile in = sh::io::read_npz(o.frames);
  const sh::io::NpyArray& frames_array = in.at("frames");
  sh::io::require_shape(frames_array, {-1, sh::motion::kFrameDims}, o.frames, "frames");
  RowMatrixXd frames = frames_array.to_matrix();
  if (in.has("normalized") && in.at("normalized").to_scalar() != 0) {
    if (o.stats.empty()) throw sh::Error(o.frames, "frames are normalised: pass --stats");
    frames = sh::motion::denormalize(frames, sh::io::load_norm_stats(o.stats));
  }
  Eigen::Vector2d origin(0, 0);
  if (in.has("origin_xz")) {
    const auto v = in.at("origin_xz").to_doubles();
    if (v.size() != 2) throw sh::Error(o.frames, "array 'origin_xz' must hold 2 values");
    origin = {v[0], v[1]};
  }
  const auto decoded = sh::motion::decode_frames(frames, origin);
  sh::motion::Clip clip;
  clip.poses = decoded.poses;
  clip.trans = decoded.trans;
  clip.fps = in.has("fps") ? in.at("fps").to_scalar() : 30.0;
  sh::datasets::write_beat2_npz(o.out, clip);
  std::printf("%s: %d frames -> %s\n", o.frames.c_str(), clip.frames(), o.out.c_str());
  return 0;
}

int run_resample(const Options& o) {
  if (!(o.fps > 0)) throw sh::Error("--fps", "must be positive");
  sh::motion::Clip clip = sh::datasets::read_beat2_npz(o.motion);
  const double src = clip.fps;
  clip.poses = sh::motion::resample_axis_angle(clip.poses, src, o.fps);
  clip.trans = sh::motion::resample_linear(clip.trans, src, o.fps);
  if (clip.expressions.rows() > 0) clip.expressions = sh::motion::resample_linear(clip.expressions, src, o.fps);
  clip.fps = o.fps;
  sh::datasets::write_beat2_npz(o.out, clip);
  std::printf("%s: %g fps -> %g fps, %d frames -> %s\n", o.motion.c_str(), src, o.fps, clip.frames(),
              o.out.c_str());
  return 0;
}

nlohmann::json stats_json(const sh::synthetic::MotionStats& s) {
  return {{"frames", s.frames},
          {"l1_diversity", s.l1_diversity},
          {"wrist_speed_m_s", s.wrist_speed},
          {"torso_speed_m_s", s.torso_speed},
          {"head_speed_m_s", s.head_speed},
          {"shoulder_speed_m_s", s.shoulder_speed},
          {"elbow_speed_m_s", s.elbow_speed},
          {"finger_speed_m_s", s.finger_speed},
          {"still_fraction", s.still_fraction},
          {"holds", s.holds},
          {"hold_median_s", s.hold_median_s},
          {"strokes_per_s", s.strokes_per_s},
          {"stroke_period_median_s", s.stroke_period_median_s}};
}

void print_stats_row(const std::string& name, int clips, const sh::synthetic::MotionStats& s) {
  std::printf("%-10s %5d %7.1f %9.2f %6.3f %6.3f %6.3f %6.3f %6.3f %6.2f %6.2f %7.2f %7.2f\n", name.c_str(), clips,
              s.frames / s.fps, s.l1_diversity, s.wrist_speed, s.elbow_speed, s.torso_speed, s.head_speed,
              s.finger_speed, s.still_fraction, s.hold_median_s, s.strokes_per_s, s.stroke_period_median_s);
}

// Root-fixed joints (the evaluation protocol's) of each clip, pooled per emotion.
int run_stats(const Options& o) {
  sh::Report report("motion stats");
  std::vector<std::string> files = o.motions;
  if (!o.dir.empty()) {
    for (const auto& c : sh::datasets::scan_beat2(o.dir).clips) {
      if (c.motion.empty() || (!o.split.empty() && c.split != o.split)) continue;
      files.push_back(c.motion.string());
    }
  }
  if (files.empty()) throw sh::Error(o.dir.empty() ? "stats" : o.dir, "no motion files to measure");
  const sh::body::BodyModel model = sh::body::load_body(o.body, {});
  std::map<std::string, std::vector<sh::synthetic::MotionStats>> by_emotion;
  std::vector<sh::synthetic::MotionStats> all;
  nlohmann::json clips = nlohmann::json::array();
  for (const std::string& f : files) {
    const sh::motion::Clip clip = sh::datasets::read_beat2_npz(f);
    const RowMatrixXd joints =
        sh::body::joint_positions(model, clip.betas, clip.poses, RowMatrixXd::Zero(clip.frames(), 3));
    const std::string emotion = clip.emotion >= 0 ? sh::motion::emotion_name(clip.emotion) : "unknown";
    // --window-seconds: consecutive pieces of that length, each measured as a clip (diversity
    // grows with clip length: compare clips of one length).
    const int n = o.window_s > 0 ? static_cast<int>(std::lround(o.window_s * clip.fps)) : clip.frames();
    if (n < 3) throw sh::Error("--window-seconds", "must cover at least 3 frames");
    for (int a = 0; a + n <= clip.frames(); a += n) {
      const sh::synthetic::MotionStats s = sh::synthetic::motion_stats(joints.middleRows(a, n), clip.fps);
      by_emotion[emotion].push_back(s);
      all.push_back(s);
      nlohmann::json j = stats_json(s);
      j["motion"] = f;
      j["emotion"] = emotion;
      j["first_frame"] = a;
      clips.push_back(j);
    }
  }
  if (all.empty()) throw sh::Error("--window-seconds", "longer than every clip");
  std::printf("%-10s %5s %7s %9s %6s %6s %6s %6s %6s %6s %6s %7s %7s\n", "emotion",
              o.window_s > 0 ? "pieces" : "clips", "s", "diversity",
              "wrist", "elbow", "torso", "head", "finger", "still", "hold", "strk/s", "period");
  nlohmann::json pooled;
  for (const auto& [e, v] : by_emotion) {
    const auto p = sh::synthetic::pool_stats(v);
    print_stats_row(e, static_cast<int>(v.size()), p);
    pooled[e] = stats_json(p);
  }
  const auto p = sh::synthetic::pool_stats(all);
  print_stats_row("all", static_cast<int>(all.size()), p);
  pooled["all"] = stats_json(p);
  std::printf("(speeds m/s; still: fraction of frames with both wrists below %.2f m/s; hold: median still run of "
              "at least %.1f s; strokes per s and the median period between one wrist's strokes; body %s)\n",
              sh::synthetic::kStillSpeed, sh::synthetic::kMinHold, model.name.c_str());
  report.inputs()["body"] = model.name;
  report.metrics()["emotions"] = pooled;
  report.metrics()["clips"] = clips;
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"SMPL-X motion files: FK, 333-d encode/decode, resampling"};
  app.require_subcommand(1);
  Options o;

  auto* fk = app.add_subcommand("fk", "joint positions (T x 55 x 3) through a body model");
  fk->add_option("--motion", o.motion, "BEAT2 npz")->required();
  fk->add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in)");
  fk->add_flag("--flat-hand-mean", o.flat_hand_mean, "hand poses are absolute (no MANO mean added)");
  fk->add_option("--out", o.out, "output npz (joints, fps, body)")->required();
  fk->add_option("--report", o.report, "JSON report");

  auto* encode = app.add_subcommand("encode", "BEAT2 npz -> 333-d frames npz");
  encode->add_option("--motion", o.motion, "BEAT2 npz")->required();
  encode->add_option("--stats", o.stats, "normalise with these statistics (npz mean, std)");
  encode->add_option("--out", o.out, "output npz (frames, origin_xz, fps)")->required();

  auto* decode = app.add_subcommand("decode", "333-d frames npz -> BEAT2 npz");
  decode->add_option("--frames", o.frames, "frames npz from encode")->required();
  decode->add_option("--stats", o.stats, "statistics, if the frames are normalised");
  decode->add_option("--out", o.out, "output BEAT2 npz")->required();

  auto* resample = app.add_subcommand("resample", "change the frame rate of a BEAT2 npz");
  resample->add_option("--motion", o.motion, "BEAT2 npz")->required();
  resample->add_option("--fps", o.fps, "target frame rate")->required();
  resample->add_option("--out", o.out, "output BEAT2 npz")->required();

  auto* stats = app.add_subcommand("stats", "how clips move, per emotion (speeds, diversity, holds, strokes)");
  stats->add_option("--motion", o.motions, "BEAT2 npz files");
  stats->add_option("--dir", o.dir, "a BEAT2-layout folder (all its motion files, or --split's)");
  stats->add_option("--split", o.split, "with --dir: train, val, test or additional");
  stats->add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in)");
  stats->add_option("--window-seconds", o.window_s, "measure consecutive pieces of this length (default: whole clips)");
  stats->add_option("--report", o.report, "JSON report (per emotion and per clip)");

  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-motion", [&] {
    if (fk->parsed()) return run_fk(o);
    if (encode->parsed()) return run_encode(o);
    if (decode->parsed()) return run_decode(o);
    if (stats->parsed()) return run_stats(o);
    return run_resample(o);
  });
}
