// The corpus: plan (which speaker reads which sentence id), generate on worker threads, write
// every file atomically in the BEAT2 layout, and the report.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"
#include "sh/synthetic/corpus.h"
#include "sh/synthetic/measure.h"

namespace sh::synthetic {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", x);
  return buf;
}

std::string textgrid(const GeneratedClip& c) {
  const double end = static_cast<double>(c.audio.samples.size()) / c.audio.sample_rate;
  struct Interval {
    double a, b;
    std::string text;
  };
  std::vector<Interval> iv;
  double t = 0;
  for (const auto& w : c.words) {
    if (w.end_s <= w.begin_s || w.begin_s < t) continue;
    if (w.begin_s > t) iv.push_back({t, w.begin_s, ""});
    std::string text;
    for (char ch : w.text) text += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    iv.push_back({w.begin_s, w.end_s, text});
    t = w.end_s;
  }
  if (t < end) iv.push_back({t, end, ""});
  std::ostringstream s;
  s << "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0 \nxmax = " << fmt(end)
    << " \ntiers? <exists> \nsize = 1 \nitem []: \n    item [1]:\n        class = \"IntervalTier\" \n"
    << "        name = \"words\" \n        xmin = 0 \n        xmax = " << fmt(end) << " \n"
    << "        intervals: size = " << iv.size() << " \n";
  for (size_t i = 0; i < iv.size(); ++i) {
    s << "        intervals [" << i + 1 << "]:\n            xmin = " << fmt(iv[i].a) << " \n            xmax = "
      << fmt(iv[i].b) << " \n            text = \"" << iv[i].text << "\" \n";
  }
  return s.str();
}

// A clip is held out only when its speaker already has a train clip of the same emotion (an
// earlier cycle through the emotions), as in BEAT2, whose test recordings are of speakers and
// emotions it trains on: held-out clips then measure new sentences and gestures, not a style
// never seen. Within later cycles the held-out emotions rotate with the speaker and the cycle
// (2 of 8: 12.5 % val, 12.5 % test of those cycles).
std::string split_of(int emotion, int cycle, int speaker_index) {
  if (cycle == 0) return "train";
  const int k = (emotion + 2 * speaker_index + cycle) % 8;
  return k == 6 ? "val" : k == 7 ? "test" : "train";
}

json speaker_json(const SpeakerStyle& s) {
  return {{"id", s.id},
          {"name", s.name},
          {"voice", s.voice},
          {"pitch_offset", s.pitch_offset},
          {"rate_offset_wpm", s.rate_offset},
          {"handedness", s.handedness > 0 ? "right" : "left"},
          {"gesture_rate", s.gesture_rate},
          {"amplitude_scale", s.amplitude_scale},
          {"rest", rest_kind_name(s.rest)},
          {"rest_offset_m", {s.rest_offset.x(), s.rest_offset.y(), s.rest_offset.z()}},
          {"lean_rad", s.lean},
          {"head_tilt_rad", s.head_tilt},
          {"stance_rad", s.stance},
          {"betas", {s.betas[0], s.betas[1]}}};
}

}  // namespace

ProfileDefaults profile_defaults(const std::string& profile) {
  if (profile == "standard") return {10.0, 4, 60.0};
  if (profile == "tiny") return {15.0, 2, 7.5};
  throw Error("profile", "unknown profile '" + profile + "' (standard or tiny)");
}

std::vector<ClipSpec> plan_corpus(const CorpusOptions& o) {
  const ProfileDefaults pd = profile_defaults(o.profile);
  if (!(o.minutes > 0) || o.minutes > 100000) throw Error("minutes", "must be > 0");
  const std::vector<SpeakerStyle> speakers = make_speakers(o.speakers, o.seed);
  double clip_s = o.clip_s > 0 ? o.clip_s : pd.clip_s;
  const int S = static_cast<int>(speakers.size());
  // At most 118 sentence ids per speaker: longer clips rather than reused ids.
  clip_s = std::max(clip_s, o.minutes * 60.0 / (118.0 * S));
  const int n = std::max(1, static_cast<int>(std::ceil(o.minutes * 60.0 / clip_s - 1e-9)));
  // The i-th clip of every speaker has the same sentence id: emotions in turn, each taking
  // the next id of its range (ranges that run out are skipped).
  std::vector<int> sentence_of;
  {
    int used[motion::kNumEmotions] = {0};
    int e = 0;
    const int per_speaker = (n + S - 1) / S;
    while (static_cast<int>(sentence_of.size()) < per_speaker) {
      for (int tries = 0; tries < motion::kNumEmotions; ++tries, e = (e + 1) % motion::kNumEmotions) {
        const datasets::SentenceRange r = datasets::emotion_sentences(e);
        if (r.first + used[e] <= r.last) break;
      }
      sentence_of.push_back(datasets::emotion_sentences(e).first + used[e]++);
      e = (e + 1) % motion::kNumEmotions;
    }
  }
  std::vector<ClipSpec> plan;
  for (int c = 0; c < n; ++c) {
    ClipSpec spec;
    spec.speaker = speakers[static_cast<size_t>(c % S)];
    spec.sentence_id = sentence_of[static_cast<size_t>(c / S)];
    spec.recording_type = 0;
    spec.target_s = clip_s;
    spec.seed = o.seed;
    plan.push_back(spec);
  }
  return plan;
}

CorpusResult generate_corpus(const CorpusOptions& o, const std::function<void(int, int)>& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.out.empty()) throw Error("out", "no output folder given");
  const std::vector<ClipSpec> plan = plan_corpus(o);
  const fs::path manifest_path = o.out / "synthetic.json";

  // Refuse to mix with a folder this generator did not make; replace what it made before.
  std::error_code ec;
  if (fs::exists(o.out, ec)) {
    if (!fs::is_directory(o.out, ec)) throw Error(o.out.string(), "exists and is not a folder");
    if (!fs::is_empty(o.out, ec)) {
      if (!fs::exists(manifest_path)) {
        throw Error(o.out.string(), "folder is not empty and was not made by the generator (no synthetic.json); "
                                    "choose an empty or new folder");
      }
      const json old = json::parse(read_file(manifest_path), nullptr, false);
      if (old.is_discarded() || !old.contains("files")) throw Error(manifest_path.string(), "is not a generator manifest");
      for (const auto& f : old["files"]) fs::remove(o.out / f.get<std::string>(), ec);
      fs::remove(manifest_path, ec);
    }
  }
  fs::create_directories(o.out / "smplxflame_30");
  fs::create_directories(o.out / "wave16k");
  fs::create_directories(o.out / "textgrid");

  // How many earlier clips of the same speaker and emotion each clip has, for the split.
  std::vector<int> cycle_of(plan.size());
  {
    std::map<std::pair<int, int>, int> count;
    for (size_t i = 0; i < plan.size(); ++i) {
      cycle_of[i] = count[{plan[i].speaker.id, datasets::emotion_from_sentence(plan[i].sentence_id)}]++;
    }
  }

  std::vector<json> results(plan.size());
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex progress_mutex, error_mutex;
  std::string first_error;
  auto worker = [&] {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= plan.size()) return;
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error.empty()) return;
      }
      try {
        const ClipSpec& spec = plan[i];
        const std::string id = spec.id();
        GeneratedClip clip = generate_clip(spec);
        datasets::write_beat2_npz(o.out / "smplxflame_30" / (id + ".npz"), clip.motion);
        io::write_wav(o.out / "wave16k" / (id + ".wav"), clip.audio, io::WavEncoding::kPcm16);
        write_file_atomic(o.out / "textgrid" / (id + ".TextGrid"), textgrid(clip));
        json strokes = json::array(), onsets = json::array();
        for (const Stroke& s : clip.strokes) strokes.push_back({{"time_s", s.time_s}, {"hand", s.hand}});
        for (double t : clip.onsets_s) onsets.push_back(t);
        json phrases = json::array();
        for (const auto& [a, b] : clip.phrases) phrases.push_back({a, b});
        results[i] = {{"id", id},
                      {"speaker", spec.speaker.id},
                      {"sentence_id", spec.sentence_id},
                      {"emotion", motion::emotion_name(clip.motion.emotion)},
                      {"split", split_of(datasets::emotion_from_sentence(spec.sentence_id), cycle_of[i],
                                        (spec.speaker.id - 1) % 8)},
                      {"transcript", clip.transcript},
                      {"phrases_s", phrases},
                      {"onsets_s", onsets},
                      {"strokes", strokes},
                      {"metrics", clip.metrics}};
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = e.what();
        return;
      }
      const int d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(d, static_cast<int>(plan.size()));
      }
    }
  };
  const int threads = std::clamp(o.threads, 1, 64);
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (!first_error.empty()) throw Error(o.out.string(), "generation failed: " + first_error);

  // ---- csv, manifest, summary ----
  std::string csv = "id,type\n";
  json files = json::array(), clips = json::array();
  for (const json& r : results) {
    const std::string id = r["id"];
    csv += id + "," + r["split"].get<std::string>() + "\n";
    for (const std::string& f : {"smplxflame_30/" + id + ".npz", "wave16k/" + id + ".wav", "textgrid/" + id + ".TextGrid"}) {
      files.push_back(f);
    }
    clips.push_back(r);
  }
  files.push_back("train_test_split.csv");
  write_file_atomic(o.out / "train_test_split.csv", csv);

  json per_emotion = json::object();
  double seconds = 0, min_clear = 1e9, max_speed = 0, max_elbow = 0;
  std::vector<double> medians;
  std::map<std::string, std::pair<double, double>> speed;  // emotion -> (sum of speed x frames, frames)
  for (const json& r : results) {
    const json& m = r["metrics"];
    const double s = m["seconds"];
    seconds += s;
    const std::string e = r["emotion"];
    if (!per_emotion.contains(e)) per_emotion[e] = {{"clips", 0}, {"seconds", 0.0}};
    per_emotion[e]["clips"] = per_emotion[e].value("clips", 0) + 1;
    per_emotion[e]["seconds"] = per_emotion[e].value("seconds", 0.0) + s;
    speed[e].first += m["mean_hand_speed_m_s"].get<double>() * m["frames"].get<double>();
    speed[e].second += m["frames"].get<double>();
    if (m["strokes_detected"].get<int>() > 0) medians.push_back(m["stroke_onset_median_ms"]);
    min_clear = std::min(min_clear, m["torso_clearance_m"].get<double>());
    max_speed = std::max(max_speed, m["max_angular_speed_rad_s"].get<double>());
    max_elbow = std::max(max_elbow, m["max_elbow_flexion_rad"].get<double>());
  }
  for (auto& [e, sp] : speed) per_emotion[e]["mean_hand_speed_m_s"] = sp.second > 0 ? sp.first / sp.second : 0.0;
  auto emotion_speed = [&](const char* e) { return speed.count(e) && speed[e].second > 0 ? speed[e].first / speed[e].second : 0.0; };
  const double active = (emotion_speed("anger") + emotion_speed("happiness")) / 2;
  const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  json speakers = json::array();
  for (const SpeakerStyle& s : make_speakers(o.speakers, o.seed)) speakers.push_back(speaker_json(s));
  json summary = {{"clips", results.size()},
                  {"seconds", seconds},
                  {"minutes", seconds / 60.0},
                  {"speakers", o.speakers},
                  {"emotions", per_emotion},
                  {"stroke_onset_median_ms_over_clips", medians.empty() ? 0.0 : median(medians)},
                  {"hand_speed_active_over_sadness",
                   emotion_speed("sadness") > 0 ? active / emotion_speed("sadness") : 0.0},
                  {"min_torso_clearance_m", min_clear},
                  {"max_angular_speed_rad_s", max_speed},
                  {"max_elbow_flexion_rad", max_elbow},
                  {"generation_s", gen_s},
                  {"espeak", speech::espeak_version()}};
  json config = {{"minutes", o.minutes},
                 {"speakers", o.speakers},
                 {"seed", o.seed},
                 {"profile", o.profile},
                 {"clip_s", plan.front().target_s}};
  // The manifest holds nothing that changes between runs (no times), so it is deterministic too.
  json manifest = {{"generator", "socialhumanoid synthetic corpus"},
                   {"layout", "BEAT2"},
                   {"config", config},
                   {"speakers", speakers},
                   {"clips", clips},
                   {"files", files}};
  write_file_atomic(manifest_path, manifest.dump(1) + "\n");

  CorpusResult result;
  config["threads"] = threads;  // in the report only: the files do not depend on it
  result.report = {{"config", config}, {"summary", summary}, {"speakers", speakers}, {"clips", clips}};
  result.clips = static_cast<int>(results.size());
  result.seconds = seconds;
  return result;
}

}  // namespace sh::synthetic
