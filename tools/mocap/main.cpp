// socialhumanoid mocap: raw captures to BEAT2 takes (AffectMoCap's pipeline).
//   inspect  what a C3D, Motive CSV or BVH file holds (markers, labels, rate, frames, gaps)
//   clean    swaps repaired, gaps filled, zero-phase low-pass; a cleaned C3D and a per-marker report
//   fit      clean, then SMPL-X in two stages (subject shape and offsets, then every frame),
//            written as a BEAT2 take (30 fps npz + 16 kHz wav) with its emotion and speaker
//   import   BVH (CMU, LAFAN1, Mixamo) or AMASS npz into the BEAT2 layout, so `retarget` takes it
// Inputs may be folders (every capture inside, one after another); a take already written is
// skipped (unless --force), so an interrupted batch resumes where it stopped.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/tool.h"
#include "sh/datasets/beat2.h"
#include "sh/io/bvh.h"
#include "sh/io/c3d.h"
#include "sh/io/config.h"
#include "sh/io/motive_csv.h"
#include "sh/mocap/clean.h"
#include "sh/mocap/fit.h"
#include "sh/mocap/layout.h"
#include "sh/mocap/resume.h"
#include "sh/mocap/skeleton_import.h"
#include "sh/mocap/take.h"
#include "sh/motion/clip.h"
#include "sh/motion/resample.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Options {
  std::vector<std::string> inputs;
  std::string layout = "motive-baseline", out, report, config, body, audio, gloves, sync = "offset", format, joint_map;
  std::vector<std::string> set;
  std::string emotion = "neutral", speaker_name = "actor", split = "train";
  int speaker = 1, take = 0, threads = 2, block_frames = 9000;
  double audio_offset = 0.0, scale = 0.0;
  bool no_clean = false, no_analog = false, force = false;
};

std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// Every capture a path names: the file, or the folder's files with the given extensions.
std::vector<fs::path> expand(const std::vector<std::string>& inputs, const std::vector<std::string>& exts) {
  std::vector<fs::path> files;
  for (const std::string& in : inputs) {
    if (!fs::exists(in)) throw sh::Error(in, "no such file or folder");
    if (!fs::is_directory(in)) {
      files.emplace_back(in);
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& e : fs::recursive_directory_iterator(in)) {
      if (!e.is_regular_file() || e.path().filename().string().front() == '.') continue;
      if (std::find(exts.begin(), exts.end(), lower_ext(e.path())) != exts.end()) found.push_back(e.path());
    }
    std::sort(found.begin(), found.end());
    if (found.empty()) throw sh::Error(in, "holds no capture files");
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

// Markers from a C3D or Motive CSV (metres, their own frame); Motive's start time if known.
sh::io::MarkerTrajectories read_markers(const fs::path& path, bool analog, std::optional<double>* start_of_day) {
  const std::string ext = lower_ext(path);
  if (ext == ".c3d") {
    sh::io::C3dOptions o;
    o.read_analog = analog;
    return sh::io::read_c3d(path, o).points;
  }
  if (ext == ".csv") {
    sh::io::MotiveCsv csv = sh::io::read_motive_csv(path);
    if (start_of_day) {
      const auto it = csv.metadata.find("Capture Start Time");
      if (it != csv.metadata.end()) *start_of_day = sh::mocap::motive_start_time_of_day(it->second);
    }
    return csv.markers;
  }
  throw sh::Error(path.string(), "not a marker capture (.c3d or Motive .csv)");
}

// Every configurable setting, listed once: visit(key, &field) for each. The same list writes the
// defaults (and so the resolved config in the report) and reads the user's file and --set.
template <typename Visit>
void config_fields(sh::mocap::CleanOptions& c, sh::mocap::FitOptions& f, Visit&& visit) {
  visit("/clean/swap_tolerance_m", &c.swaps.tolerance_m);
  visit("/clean/spline_max_gap_s", &c.gaps.spline_max_gap_s);
  visit("/clean/rigid_max_gap_s", &c.gaps.rigid_max_gap_s);
  visit("/clean/cutoff_hz", &c.lowpass.cutoff_hz);
  visit("/clean/filter_order", &c.lowpass.order);
  visit("/fit/subject_frames", &f.subject_frames);
  visit("/fit/seed", &f.seed);
  visit("/fit/num_betas", &f.num_betas);
  visit("/fit/fit_offsets", &f.fit_offsets);
  visit("/fit/subject_iterations", &f.subject_iterations);
  visit("/fit/frame_iterations", &f.frame_iterations);
  visit("/fit/min_markers", &f.min_markers);
  sh::mocap::FitWeights& w = f.weights;
  visit("/fit/weights/data", &w.data);
  visit("/fit/weights/body_prior", &w.body_prior);
  visit("/fit/weights/hand_prior", &w.hand_prior);
  visit("/fit/weights/velocity", &w.velocity);
  visit("/fit/weights/spine_coupling", &w.spine_coupling);
  visit("/fit/weights/hold", &w.hold);
  visit("/fit/weights/missing_boost", &w.missing_boost);
  visit("/fit/weights/subject_data", &w.subject_data);
  visit("/fit/weights/subject_betas", &w.subject_betas);
  visit("/fit/weights/subject_offset", &w.subject_offset);
  visit("/fit/weights/subject_body_prior", &w.subject_body_prior);
  visit("/fit/weights/anneal", &w.anneal);
}

json defaults() {
  sh::mocap::CleanOptions c;
  sh::mocap::FitOptions f;
  json cfg = json::object();
  config_fields(c, f, [&](const char* key, const auto* value) { cfg[json::json_pointer(key)] = *value; });
  return cfg;
}

json resolved_config(const Options& o, sh::mocap::CleanOptions* c, sh::mocap::FitOptions* f) {
  json cfg = sh::io::resolve_config(defaults(), o.config, o.set);
  config_fields(*c, *f, [&](const char* key, auto* value) {
    try {
      *value = cfg.at(json::json_pointer(key)).get<std::decay_t<decltype(*value)>>();
    } catch (const json::exception& e) {
      std::string dotted = key + 1;  // "/fit/weights/data" -> "fit.weights.data"
      std::replace(dotted.begin(), dotted.end(), '/', '.');
      throw sh::Error(o.config.empty() ? "--set" : o.config,
                      dotted + ": " + cfg[json::json_pointer(key)].dump() + " is not a valid value (" + e.what() + ")");
    }
  });
  f->threads = o.threads;
  return cfg;
}

std::vector<int> segments_of(const sh::mocap::MarkerLayout& layout, const sh::io::MarkerTrajectories& m) {
  std::vector<int> seg(static_cast<size_t>(m.num_markers()), -1);
  for (int i = 0; i < m.num_markers(); ++i) {
    const std::string& label = m.labels[static_cast<size_t>(i)];
    const auto colon = label.rfind(':');
    int k = layout.find(colon == std::string::npos ? label : label.substr(colon + 1));
    if (k >= 0) seg[static_cast<size_t>(i)] = layout.markers[static_cast<size_t>(k)].joint;
  }
  return seg;
}

int run_inspect(const Options& o) {
  sh::Report report("mocap inspect");
  json files = json::array();
  for (const fs::path& p : expand(o.inputs, {".c3d", ".csv", ".bvh"})) {
    json f = {{"file", p.string()}};
    if (lower_ext(p) == ".bvh") {
      const sh::io::BvhMotion b = sh::io::read_bvh(p);
      int channels = b.num_channels(), ends = 0;
      for (const auto& j : b.joints) ends += j.end_site ? 1 : 0;
      std::printf("%s: BVH, %d joints (+%d end sites), %d channels, %d frames at %.6g Hz\n", p.c_str(),
                  b.num_joints() - ends, ends, channels, b.num_frames(), b.rate_hz());
      f.update({{"format", "bvh"}, {"joints", b.num_joints() - ends}, {"end_sites", ends}, {"frames", b.num_frames()},
                {"rate_hz", b.rate_hz()}});
    } else {
      const sh::io::MarkerTrajectories m = read_markers(p, !o.no_analog, nullptr);
      long missing = 0;
      json markers = json::array();
      for (int k = 0; k < m.num_markers(); ++k) {
        int miss = 0;
        for (int t = 0; t < m.num_frames(); ++t) miss += m.valid(t, k) ? 0 : 1;
        missing += miss;
        markers.push_back({{"label", m.labels[static_cast<size_t>(k)]}, {"missing", miss}});
      }
      const double frac = m.num_frames() > 0 && m.num_markers() > 0 ? double(missing) / (double(m.num_frames()) * m.num_markers()) : 0.0;
      std::printf("%s: %d markers, %d frames at %.6g Hz (%s, up %c), %.1f %% of samples missing\n", p.c_str(),
                  m.num_markers(), m.num_frames(), m.rate_hz, m.source_units.c_str(), m.up_axis, 100.0 * frac);
      std::string labels;
      for (int k = 0; k < m.num_markers() && k < 12; ++k) labels += (k ? ", " : "") + m.labels[static_cast<size_t>(k)];
      std::printf("  labels: %s%s\n", labels.c_str(), m.num_markers() > 12 ? ", ..." : "");
      f.update({{"format", lower_ext(p).substr(1)}, {"markers", m.num_markers()}, {"frames", m.num_frames()},
                {"rate_hz", m.rate_hz}, {"units", m.source_units}, {"missing_fraction", frac}, {"per_marker", markers}});
    }
    files.push_back(f);
  }
  report.outputs()["files"] = files;
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

int run_clean(const Options& o) {
  sh::mocap::CleanOptions clean;
  sh::mocap::FitOptions fit;
  const json cfg = resolved_config(o, &clean, &fit);
  if (o.inputs.size() != 1 || fs::is_directory(o.inputs[0])) throw sh::Error("clean", "takes one capture file");
  const sh::mocap::MarkerLayout layout = sh::mocap::load_layout(o.layout);
  sh::io::MarkerTrajectories m = read_markers(o.inputs[0], false, nullptr);
  const sh::mocap::CleanReport r = sh::mocap::clean_markers(&m, segments_of(layout, m), clean);
  sh::io::write_c3d(o.out, m);
  std::printf("%s: %zu swaps repaired, %d gaps filled (%d spline, %d rigid), %d left; jitter %.2f -> %.2f mm -> %s\n",
              o.inputs[0].c_str(), r.swaps.size(), r.totals.gaps_spline + r.totals.gaps_rigid, r.totals.gaps_spline,
              r.totals.gaps_rigid, r.totals.gaps_left, r.totals.jitter_before_mm, r.totals.jitter_after_mm,
              o.out.c_str());
  sh::Report report("mocap clean");
  report.config() = cfg;
  report.inputs()["capture"] = o.inputs[0];
  report.outputs()["cleaned"] = o.out;
  report.metrics()["clean"] = r.to_json();
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

// One capture through cleaning and fitting into a take; returns its report entry.
json fit_one(const Options& o, const fs::path& path, const sh::body::BodyModel& body,
             const sh::mocap::MarkerLayout& layout, const sh::mocap::CleanOptions& clean,
             const sh::mocap::FitOptions& fit, sh::mocap::TakeLabels labels) {
  std::optional<double> start;
  sh::io::MarkerTrajectories m = read_markers(path, false, &start);
  json entry = {{"capture", path.string()}, {"markers", m.num_markers()}, {"frames", m.num_frames()},
                {"rate_hz", m.rate_hz}};
  const auto now = [] { return std::chrono::steady_clock::now(); };
  const auto seconds_since = [&](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(now() - t).count();
  };
  auto t0 = now();
  if (!o.no_clean) entry["clean"] = sh::mocap::clean_markers(&m, segments_of(layout, m), clean).to_json();
  entry["clean_seconds"] = seconds_since(t0);
  const sh::io::MarkerTrajectories body_frame = sh::mocap::to_body_frame(m);
  const sh::io::MarkerTrajectories at30 =
      std::abs(m.rate_hz - 30.0) < 1e-9 ? body_frame : sh::mocap::resample_markers(body_frame, 30.0);
  // Unfinished work of this take lives here until the take is written (a rerun resumes it).
  const fs::path partial = fs::path(o.out) / ".partial" / sh::mocap::take_id(labels);
  t0 = now();
  const sh::mocap::SubjectFit subject = sh::mocap::fit_subject_resumable(body, layout, at30, fit, partial);
  entry["subject_seconds"] = seconds_since(t0);
  std::optional<sh::motion::RowMatrixXd> gloves;
  if (!o.gloves.empty()) {
    // The glove stream resampled onto the 30 fps frames (same start assumed: a given offset
    // shifts the speech, not the gloves).
    const sh::io::BvhMotion g = sh::io::read_bvh(o.gloves);
    const sh::motion::RowMatrixXd hands = sh::mocap::glove_hand_poses(g);
    sh::motion::RowMatrixXd h = sh::motion::resample_axis_angle(hands, g.rate_hz(), 30.0);
    sh::motion::RowMatrixXd full = sh::motion::RowMatrixXd::Zero(at30.num_frames(), 90);
    for (int t = 0; t < at30.num_frames(); ++t) full.row(t) = h.row(std::min<int>(t, static_cast<int>(h.rows()) - 1));
    gloves = full;
  }
  sh::Progress progress(path.filename().string(), at30.num_frames());
  sh::mocap::ResumeStats resumed;
  const sh::mocap::FrameFits fits =
      sh::mocap::fit_frames_resumable(body, subject, at30, fit, gloves ? &*gloves : nullptr, partial, o.block_frames,
                                      [&](int done, int) { progress.update(done); }, &resumed);
  progress.finish();
  if (resumed.blocks_loaded > 0) {
    std::printf("%s: resumed, %d of %d blocks were already fitted\n", path.c_str(), resumed.blocks_loaded,
                resumed.blocks_loaded + resumed.blocks_fitted);
  }
  const sh::motion::Clip clip = sh::mocap::fitted_clip(fits, subject.betas, 30.0, labels);
  double offset = o.audio_offset;
  if (o.sync == "timecode") {
    if (!start) throw sh::Error(path.string(), "--sync timecode needs a Motive CSV with a Capture Start Time");
    const auto wav_start = sh::mocap::wav_start_time_of_day(o.audio);
    if (!wav_start) throw sh::Error(o.audio, "--sync timecode needs a Broadcast-WAV time reference (bext chunk)");
    offset = *start - *wav_start;
  }
  fs::path npz;
  if (!o.audio.empty()) {
    npz = sh::mocap::write_take(o.out, clip, o.audio, offset, o.split);
  } else {
    npz = fs::path(o.out) / "smplxflame_30" / (clip.id + ".npz");
    fs::create_directories(npz.parent_path());
    sh::datasets::write_beat2_npz(npz, clip);
    sh::mocap::add_to_split_csv(o.out, clip.id, o.split);
  }
  json per_marker = json::array();
  for (int k = 0; k < fits.residual.cols(); ++k) {
    double sq = 0;
    int n = 0;
    for (int t = 0; t < fits.residual.rows(); ++t) {
      if (!std::isnan(fits.residual(t, k))) sq += fits.residual(t, k) * fits.residual(t, k), ++n;
    }
    per_marker.push_back({{"marker", fits.marker_names[static_cast<size_t>(k)]},
                          {"rms_mm", n ? 1e3 * std::sqrt(sq / n) : 0.0}, {"samples", n}});
  }
  json per_frame = json::array();
  for (int t = 0; t < fits.residual.rows(); ++t) {
    double sq = 0;
    int n = 0;
    for (int k = 0; k < fits.residual.cols(); ++k) {
      if (!std::isnan(fits.residual(t, k))) sq += fits.residual(t, k) * fits.residual(t, k), ++n;
    }
    per_frame.push_back(n ? 1e3 * std::sqrt(sq / n) : 0.0);
  }
  fs::remove_all(partial);
  std::printf("%s: %d frames at 30 fps fitted in %.1f s (%.0f frames/s), marker RMS %.2f mm (subject %.2f mm) -> %s\n",
              path.c_str(), static_cast<int>(fits.poses.rows()), fits.seconds, fits.poses.rows() / fits.seconds,
              1e3 * fits.rms_m, 1e3 * subject.rms_m, npz.c_str());
  entry.update({{"take", clip.id}, {"npz", npz.string()}, {"betas", std::vector<double>(subject.betas.data(), subject.betas.data() + subject.betas.size())},
                {"subject_frames", subject.frames}, {"subject_rms_mm", 1e3 * subject.rms_m},
                {"ignored_labels", subject.ignored_labels},
                {"rms_mm", 1e3 * fits.rms_m}, {"fit_seconds", fits.seconds},
                {"frames_per_second", fits.poses.rows() / fits.seconds}, {"unfitted_frames", fits.unfitted_frames.size()},
                {"per_marker", per_marker}, {"per_frame_rms_mm", per_frame}, {"speech_offset_s", offset},
                {"blocks_resumed", resumed.blocks_loaded}});
  return entry;
}

int run_fit(const Options& o) {
  sh::mocap::CleanOptions clean;
  sh::mocap::FitOptions fit;
  const json cfg = resolved_config(o, &clean, &fit);
  sh::mocap::TakeLabels labels;
  labels.emotion = sh::motion::emotion_from_name(o.emotion);
  if (labels.emotion < 0) throw sh::Error("--emotion", "unknown emotion '" + o.emotion + "'");
  labels.speaker = o.speaker;
  labels.speaker_name = o.speaker_name;
  labels.take = o.take;
  sh::mocap::take_id(labels);  // refuse bad labels before any work
  const sh::body::BodyModel body = sh::body::load_body(o.body);
  const sh::mocap::MarkerLayout layout = sh::mocap::load_layout(o.layout);  // once for the batch
  const std::vector<fs::path> files = expand(o.inputs, {".c3d", ".csv"});
  if (files.size() > 1 && !o.audio.empty()) throw sh::Error("--audio", "one speech file serves one capture, not a folder");
  sh::Report report("mocap fit");
  report.config() = cfg;
  json takes = json::array();
  for (size_t i = 0; i < files.size(); ++i) {
    sh::mocap::TakeLabels l = labels;
    l.take = labels.take + static_cast<int>(i);
    const fs::path done = fs::path(o.out) / "smplxflame_30" / (sh::mocap::take_id(l) + ".npz");
    if (!o.force && fs::exists(done)) {
      std::printf("%s: %s already written, skipped\n", files[i].c_str(), done.c_str());
      takes.push_back({{"capture", files[i].string()}, {"skipped", done.string()}});
      continue;
    }
    takes.push_back(fit_one(o, files[i], body, layout, clean, fit, l));
  }
  report.outputs()["takes"] = takes;
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

int run_import(const Options& o) {
  sh::mocap::CleanOptions clean;
  sh::mocap::FitOptions fit;
  const json cfg = resolved_config(o, &clean, &fit);
  const sh::body::BodyModel body = sh::body::load_body(o.body);
  sh::Report report("mocap import");
  report.config() = cfg;
  json items = json::array();
  const fs::path dir = fs::path(o.out) / "smplxflame_30";
  for (const fs::path& p : expand(o.inputs, {".bvh", ".npz"})) {
    const fs::path out = dir / (p.stem().string() + ".npz");
    if (!o.force && fs::exists(out)) {
      std::printf("%s: %s already written, skipped\n", p.c_str(), out.c_str());
      continue;
    }
    sh::motion::Clip clip;
    json item = {{"input", p.string()}};
    if (lower_ext(p) == ".npz") {
      clip = sh::mocap::read_amass_npz(p, body);
    } else {
      const sh::io::BvhMotion bvh = sh::io::read_bvh(p);
      const sh::mocap::JointMap map =
          o.joint_map.empty() ? sh::mocap::detect_joint_map(bvh) : sh::mocap::builtin_joint_map(o.joint_map);
      const sh::io::MarkerTrajectories joints = sh::mocap::bvh_joint_markers(bvh, map, o.scale, body);
      const sh::io::MarkerTrajectories at30 = sh::mocap::resample_markers(joints, 30.0);
      sh::mocap::FitOptions f = fit;
      f.min_markers = 8;
      const sh::mocap::MarkerLayout layout = sh::mocap::joint_marker_layout(map);
      const sh::mocap::SubjectFit subject = sh::mocap::fit_subject(body, layout, at30, f);
      sh::Progress progress(p.filename().string(), at30.num_frames());
      const sh::mocap::FrameFits fits =
          sh::mocap::fit_frames(body, subject, at30, f, nullptr, [&](int d, int) { progress.update(d); });
      progress.finish();
      clip.fps = 30.0;
      clip.poses = fits.poses;
      clip.trans = fits.trans;
      clip.betas = subject.betas;
      item.update({{"joints", at30.num_markers()}, {"rms_mm", 1e3 * fits.rms_m}, {"fit_seconds", fits.seconds}});
      std::printf("%s: %d BVH joints fitted, %d frames at 30 fps, joint RMS %.1f mm\n", p.c_str(), at30.num_markers(),
                  clip.frames(), 1e3 * fits.rms_m);
    }
    fs::create_directories(dir);
    sh::datasets::write_beat2_npz(out, clip);
    item.update({{"npz", out.string()}, {"frames", clip.frames()}});
    std::printf("%s -> %s (%d frames at 30 fps)\n", p.c_str(), out.c_str(), clip.frames());
    items.push_back(item);
  }
  report.outputs()["imported"] = items;
  if (!o.report.empty()) report.write(o.report);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Marker captures to SMPL-X takes in the BEAT2 layout (AffectMoCap's pipeline)"};
  app.require_subcommand(1);
  Options o;
  auto common = [&](CLI::App* c) {
    c->add_option("--config", o.config, "YAML/JSON config (clean.*, fit.*, fit.weights.*; see docs/mocap.md)");
    c->add_option("--set", o.set, "override a config value, e.g. fit.weights.velocity=5");
    c->add_option("--report", o.report, "JSON report (per-marker and per-frame residuals)");
  };
  auto* inspect = app.add_subcommand("inspect", "what C3D, Motive CSV and BVH files hold");
  inspect->add_option("inputs", o.inputs, "files or folders")->required();
  inspect->add_flag("--no-analog", o.no_analog, "skip C3D analog samples");
  inspect->add_option("--report", o.report, "JSON report");

  auto* clean = app.add_subcommand("clean", "repair swaps, fill gaps, low-pass; write a cleaned C3D");
  clean->add_option("input", o.inputs, "C3D or Motive CSV")->required();
  clean->add_option("--layout", o.layout, "marker layout: built-in name or YAML file")->capture_default_str();
  clean->add_option("--out", o.out, "cleaned C3D")->required();
  common(clean);

  auto* fit = app.add_subcommand("fit", "clean and fit SMPL-X; write a BEAT2 take");
  fit->add_option("inputs", o.inputs, "C3D / Motive CSV files or folders")->required();
  fit->add_option("--layout", o.layout, "marker layout: built-in name or YAML file")->capture_default_str();
  fit->add_option("--out", o.out, "output folder (BEAT2 layout)")->required();
  fit->add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in)");
  fit->add_option("--emotion", o.emotion, "the take's emotion (BEAT2's eight or enthusiasm)")->capture_default_str();
  fit->add_option("--speaker", o.speaker, "speaker id")->capture_default_str();
  fit->add_option("--speaker-name", o.speaker_name, "speaker name (no '_')")->capture_default_str();
  fit->add_option("--take", o.take, "take number (picks the sentence id; +1 per file of a folder)");
  fit->add_option("--audio", o.audio, "speech recording (wav) for the take");
  fit->add_option("--audio-offset", o.audio_offset, "seconds into the speech where capture frame 0 was taken");
  fit->add_option("--sync", o.sync, "offset (use --audio-offset) or timecode (Motive start time vs the wav's bext)")
      ->check(CLI::IsMember({"offset", "timecode"}));
  fit->add_option("--split", o.split, "the takes' split in train_test_split.csv")
      ->check(CLI::IsMember({"train", "val", "test", "additional"}))
      ->capture_default_str();
  fit->add_option("--gloves", o.gloves, "glove BVH whose finger rotations become the hand pose");
  fit->add_option("--threads", o.threads, "threads for per-frame fitting")->capture_default_str();
  fit->add_flag("--no-clean", o.no_clean, "fit the markers as they are");
  fit->add_option("--block-frames", o.block_frames, "frames per resumable block of the per-frame fit")
      ->check(CLI::Range(30, 1 << 30))
      ->capture_default_str();
  fit->add_flag("--force", o.force, "fit again a take already written (default: skip it, so a batch resumes)");
  common(fit);

  auto* import = app.add_subcommand("import", "BVH (CMU, LAFAN1, Mixamo) or AMASS npz to the BEAT2 layout");
  import->add_option("inputs", o.inputs, "files or folders")->required();
  import->add_option("--out", o.out, "output folder")->required();
  import->add_option("--body", o.body, "SMPL-X model npz (default: the built-in stand-in)");
  import->add_option("--joint-map", o.joint_map, "cmu, lafan1 or mixamo (default: from the joint names)");
  import->add_option("--scale", o.scale, "metres per BVH unit (default: from the leg length)");
  import->add_flag("--force", o.force, "import again what is already written");
  import->add_option("--threads", o.threads, "threads for per-frame fitting")->capture_default_str();
  common(import);

  CLI11_PARSE(app, argc, argv);
  return sh::run_tool("socialhumanoid-mocap", [&] {
    if (inspect->parsed()) return run_inspect(o);
    if (clean->parsed()) return run_clean(o);
    if (fit->parsed()) return run_fit(o);
    return run_import(o);
  });
}
