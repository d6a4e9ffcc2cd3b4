#include "sh/eval/benchmark.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>

#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/eval/diversity.h"
#include "sh/io/wav.h"

namespace sh::eval {
namespace {

motion::RowMatrixXd protocol_joints(const body::BodyModel& body, const Eigen::VectorXd& betas,
                                    const motion::RowMatrixXd& poses) {
  return body::joint_positions(body, betas, poses, motion::RowMatrixXd::Zero(poses.rows(), 3));
}

struct Scored {
  ClipBeatScore beat;
  L1DiversitySum l1;
  int predicted_emotion = -1;
  double wrist_speed_sum = 0;  // m/s summed over frame steps (mean of the two wrists)
  int wrist_steps = 0;
};

// Motion energy as the synthetic corpus defines its emotions: the mean speed of the wrists
// (SMPL-X joints 20, 21) in the protocol's root-fixed joint positions.
void add_wrist_speed(const motion::RowMatrixXd& joints, double fps, Scored* s) {
  for (Eigen::Index t = 1; t < joints.rows(); ++t) {
    double v = 0;
    for (int j : {20, 21}) v += (joints.row(t).segment<3>(3 * j) - joints.row(t - 1).segment<3>(3 * j)).norm();
    s->wrist_speed_sum += 0.5 * v * fps;
    ++s->wrist_steps;
  }
}

// joints: protocol_joints of the motion.
Scored score_clip(const motion::Clip& motion, const motion::RowMatrixXd& joints, const datasets::ClipEntry& truth,
                  const std::vector<double>& audio_beat_times, const body::BodyModel& body,
                  const BenchmarkOptions& o, const EmotionClassifier* classifier) {
  Scored s;
  s.l1 = l1_diversity_clip(joints);
  s.beat = clip_beat_consistency(joints, audio_beat_times, o.beat);
  add_wrist_speed(joints, motion.fps, &s);
  if (classifier && motion.frames() >= 3) s.predicted_emotion = classifier->predict(body, motion);
  (void)truth;
  return s;
}

MethodRow evaluate(const std::string& name, const std::vector<datasets::ClipEntry>& truth,
                   const std::function<motion::Clip(const datasets::ClipEntry&)>& motion_of,
                   const body::BodyModel& body, const BenchmarkOptions& o, const EmotionClassifier* classifier,
                   const ClipVisitor& visit) {
  MethodRow row;
  row.name = name;
  std::vector<ClipBeatScore> beats, mismatched;
  std::vector<L1DiversitySum> l1;
  int asked = 0, matched = 0;
  double speed_sum = 0;
  int speed_steps = 0;
  const auto speech = [&](const datasets::ClipEntry& e) {
    io::Audio audio = io::read_wav(e.audio);
    if (audio.sample_rate != o.beat.sample_rate) {
      throw Error(e.audio.string(), "audio at " + std::to_string(audio.sample_rate) + " Hz, the protocol needs " +
                                        std::to_string(o.beat.sample_rate));
    }
    return audio;
  };
  std::optional<io::Audio> carried;
  for (size_t i = 0; i < truth.size(); ++i) {
    const datasets::ClipEntry& e = truth[i];
    const motion::Clip gt = datasets::read_beat2_npz(e.motion);
    const motion::Clip m = motion_of(e);
    if (visit) visit(e, m);
    // Clip i's speech was read as clip i-1's mismatched speech: read each wav once.
    const io::Audio own = carried ? std::move(*carried) : speech(e);
    carried.reset();
    const motion::RowMatrixXd joints = protocol_joints(body, gt.betas, m.poses);
    const Scored s = score_clip(m, joints, e, audio_beats(own.samples, m.frames(), o.beat), body, o, classifier);
    beats.push_back(s.beat);
    l1.push_back(s.l1);
    nlohmann::json c{{"id", e.id}, {"frames", m.frames()}, {"bc", s.beat.score}, {"audio_beats", s.beat.audio_beats},
                     {"l1div", s.l1.frames ? s.l1.sum / static_cast<double>(s.l1.frames) : 0.0},
                     {"wrist_speed_m_s", s.wrist_steps ? s.wrist_speed_sum / s.wrist_steps : 0.0}};
    if (truth.size() > 1) {
      const datasets::ClipEntry& other = truth[(i + 1) % truth.size()];
      io::Audio other_speech = speech(other);
      mismatched.push_back(clip_beat_consistency(joints, audio_beats(other_speech.samples, m.frames(), o.beat), o.beat));
      if (i + 1 < truth.size()) carried = std::move(other_speech);
      c["bc_mismatched"] = mismatched.back().score;
      c["mismatched_speech"] = other.id;
    }
    speed_sum += s.wrist_speed_sum;
    speed_steps += s.wrist_steps;
    if (classifier && e.name.emotion >= 0) {
      ++asked;
      matched += s.predicted_emotion == e.name.emotion;
      c["emotion_asked"] = motion::emotion_name(e.name.emotion);
      c["emotion_named"] = motion::emotion_name(s.predicted_emotion);
    }
    row.per_clip.push_back(c);
  }
  row.clips = static_cast<int>(truth.size());
  row.bc = dataset_beat_consistency(beats);
  if (!mismatched.empty()) row.bc_mismatched = dataset_beat_consistency(mismatched);
  row.l1div = l1_diversity(l1);
  row.wrist_speed = speed_steps ? speed_sum / speed_steps : 0.0;
  if (classifier && asked > 0) row.emotion_match = static_cast<double>(matched) / asked;
  return row;
}

std::string fmt(double v, const char* f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

std::vector<datasets::ClipEntry> split_clips(const datasets::Beat2Folder& folder, const std::string& split) {
  std::vector<datasets::ClipEntry> out;
  for (const auto& c : folder.clips) {
    if (c.split == split && !c.motion.empty() && !c.audio.empty()) out.push_back(c);
  }
  if (out.empty()) {
    throw Error(folder.root.string(), "no clips of split '" + split + "' with both motion and audio" +
                                          (folder.split_csv.empty() ? " (no train_test_split.csv)" : ""));
  }
  return out;
}

MethodRow evaluate_ground_truth(const std::vector<datasets::ClipEntry>& truth, const body::BodyModel& body,
                                const BenchmarkOptions& o, const EmotionClassifier* classifier,
                                const ClipVisitor& visit) {
  return evaluate(
      "Ground Truth", truth, [](const datasets::ClipEntry& e) { return datasets::read_beat2_npz(e.motion); }, body, o,
      classifier, visit);
}

MethodRow evaluate_predictions(const std::filesystem::path& folder, const std::vector<datasets::ClipEntry>& truth,
                               const body::BodyModel& body, const BenchmarkOptions& o,
                               const EmotionClassifier* classifier, const ClipVisitor& visit) {
  const datasets::Beat2Folder pred = datasets::scan_beat2(folder);
  std::map<std::string, std::filesystem::path> by_id;
  for (const auto& c : pred.clips) {
    if (!c.motion.empty()) by_id[c.id] = c.motion;
  }
  std::string missing;
  int n_missing = 0;
  for (const auto& e : truth) {
    if (by_id.count(e.id)) continue;
    if (++n_missing <= 5) missing += (missing.empty() ? "" : ", ") + e.id;
  }
  if (n_missing > 0) {
    throw Error(folder.string(), "no prediction for " + std::to_string(n_missing) + " of " +
                                     std::to_string(truth.size()) + " clips (" + missing +
                                     (n_missing > 5 ? ", ..." : "") + ")");
  }
  std::string name = folder.filename().string();
  if (name.empty()) name = folder.parent_path().filename().string();
  std::string nfe = "-";
  const std::filesystem::path meta = folder / "meta.json";
  if (std::filesystem::exists(meta)) {
    try {
      std::ifstream in(meta);
      const nlohmann::json j = nlohmann::json::parse(in);
      if (j.contains("name")) name = j["name"].get<std::string>();
      if (j.contains("nfe")) nfe = j["nfe"].is_string() ? j["nfe"].get<std::string>() : j["nfe"].dump();
    } catch (const nlohmann::json::exception& e) {
      throw Error(meta.string(), std::string("not valid JSON: ") + e.what());
    }
  }
  MethodRow row = evaluate(
      name, truth,
      [&](const datasets::ClipEntry& e) {
        motion::Clip m = datasets::read_beat2_npz(by_id.at(e.id));
        if (m.fps != 30.0) {
          throw Error(by_id.at(e.id).string(), "motion at " + std::to_string(m.fps) + " fps, the protocol needs 30");
        }
        return m;
      },
      body, o, classifier, visit);
  row.nfe = nfe;
  // AIST: the generator's own time per sentence, from the per-clip reports `generate --report`
  // leaves beside its motion (<id>.json: timings_s.generate, model load excluded).
  double aist_sum = 0;
  int aist_n = 0;
  for (const auto& e : truth) {
    const std::filesystem::path r = by_id.at(e.id).parent_path() / (e.id + ".json");
    if (!std::filesystem::exists(r)) continue;
    nlohmann::json j;
    try {
      std::ifstream in(r);
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& ex) {
      throw Error(r.string(), std::string("not valid JSON: ") + ex.what());
    }
    if (!j.contains("timings_s") || !j["timings_s"].contains("generate")) continue;
    aist_sum += j["timings_s"]["generate"].get<double>();
    ++aist_n;
    if (row.aist_context.is_null()) {
      row.aist_context = {{"machine", j.value("machine", nlohmann::json())},
                          {"threads", j.value("config", nlohmann::json::object()).value("threads", 0)},
                          {"parameters", j.value("metrics", nlohmann::json::object())
                                             .value("model", nlohmann::json::object())
                                             .value("parameters", int64_t(0))}};
    }
  }
  if (aist_n == static_cast<int>(truth.size())) row.aist_s = aist_sum / aist_n;
  return row;
}

EmotionClassifier train_emotion_classifier(const datasets::Beat2Folder& folder, const std::string& split,
                                           const body::BodyModel& body, const EmotionTrainOptions& options) {
  std::vector<motion::Clip> clips;
  for (const auto& c : folder.clips) {
    if (c.split == split && !c.motion.empty() && c.name.emotion >= 0) clips.push_back(datasets::read_beat2_npz(c.motion));
  }
  if (clips.empty()) throw Error(folder.root.string(), "no labelled clips of split '" + split + "' to train on");
  return EmotionClassifier::train(body, clips, options);
}

std::string format_table(const std::vector<MethodRow>& rows, const std::string& format) {
  if (format != "text" && format != "markdown" && format != "csv") {
    throw std::invalid_argument("format_table: format must be text, markdown or csv, got '" + format + "'");
  }
  const std::vector<std::string> head{"Method", "FGD x10^-1", "BC", "BC other speech", "Diversity", "Emotion match",
                                      "Wrist m/s", "NFE", "AIST s", "Clips"};
  std::vector<std::vector<std::string>> cells;
  for (const MethodRow& r : rows) {
    cells.push_back({r.name, r.fgd < 0 ? "-" : fmt(10.0 * r.fgd, "%.3f"), fmt(r.bc, "%.3f"),
                     r.bc_mismatched < 0 ? "-" : fmt(r.bc_mismatched, "%.3f"), fmt(r.l1div, "%.3f"),
                     r.emotion_match < 0 ? "-" : fmt(100.0 * r.emotion_match, "%.1f%%"), fmt(r.wrist_speed, "%.3f"), r.nfe,
                     r.aist_s < 0 ? "-" : fmt(r.aist_s, "%.4f"),
                     std::to_string(r.clips)});
  }
  std::string out;
  if (format == "csv") {
    auto line = [&](const std::vector<std::string>& v) {
      for (size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + v[i];
      out += "\n";
    };
    line(head);
    for (const auto& c : cells) line(c);
    return out;
  }
  std::vector<size_t> width(head.size());
  for (size_t i = 0; i < head.size(); ++i) width[i] = head[i].size();
  for (const auto& c : cells)
    for (size_t i = 0; i < c.size(); ++i) width[i] = std::max(width[i], c[i].size());
  auto line = [&](const std::vector<std::string>& v) {
    out += format == "markdown" ? "| " : "";
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string pad(width[i] - v[i].size(), ' ');
      out += (i == 0 ? v[i] + pad : pad + v[i]);
      out += format == "markdown" ? " | " : (i + 1 < v.size() ? "  " : "");
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    out += "\n";
  };
  line(head);
  if (format == "markdown") {
    std::vector<std::string> rule;
    for (size_t i = 0; i < head.size(); ++i) rule.push_back(std::string(width[i] - 1, '-') + (i == 0 ? "-" : ":"));
    line(rule);
  } else {
    size_t total = 0;
    for (size_t w : width) total += w + 2;
    out += std::string(total - 2, '-') + "\n";
  }
  for (const auto& c : cells) line(c);
  return out;
}

}  // namespace sh::eval
