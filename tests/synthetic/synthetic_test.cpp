// The synthetic corpus, measured from the files it writes (read back through the BEAT2 reader,
// FK on the stand-in, onsets detected afresh from the wavs): the BEAT2 check, stroke/onset
// alignment, emotion in hand speed, personal rest poses, smoothness and ranges, determinism,
// and feature/motion alignment over a 10-minute clip.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sh/audio/features.h"
#include "sh/audio/onset_precise.h"
#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/diversity.h"
#include "sh/io/wav.h"
#include "sh/synthetic/corpus.h"
#include "sh/synthetic/measure.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
namespace syn = sh::synthetic;
using nlohmann::json;

constexpr uint64_t kSeed = 7;
// A small tiny-profile corpus: 2 speakers x 4 clips of ~7.5 s (neutral, happiness, anger,
// sadness), so that each test program (ctest runs one per test) makes it in a few seconds.
constexpr double kMinutes = 1.0;
constexpr double kClipS = 7.5;

// The corpus, made once per test program (one thread: the tool test makes the same corpus
// with two and compares bytes).
struct Corpus {
  fs::path dir;
  syn::CorpusResult result;
  json manifest;
};
const Corpus& tiny() {
  static const Corpus c = [] {
    Corpus k;
    k.dir = sh::testing::temp_dir("synthetic_tiny") / "corpus";
    syn::CorpusOptions o;
    o.out = k.dir;
    o.profile = "tiny";
    o.minutes = kMinutes;
    o.speakers = 2;
    o.clip_s = kClipS;
    o.seed = kSeed;
    o.threads = 1;
    k.result = syn::generate_corpus(o);
    k.manifest = json::parse(sh::read_file(k.dir / "synthetic.json"));
    return k;
  }();
  return c;
}

struct LoadedClip {
  std::string id, emotion;
  int speaker = 0, sentence = 0;
  sh::motion::Clip motion;
  sh::io::Audio audio;
  sh::motion::RowMatrixXd joints;
};
const std::vector<LoadedClip>& loaded() {
  static const std::vector<LoadedClip> clips = [] {
    std::vector<LoadedClip> out;
    const Corpus& c = tiny();
    for (const auto& entry : sh::datasets::scan_beat2(c.dir).clips) {
      LoadedClip l;
      l.id = entry.id;
      l.motion = sh::datasets::read_beat2_npz(entry.motion);
      l.audio = sh::io::read_wav(entry.audio);
      l.emotion = sh::motion::emotion_name(l.motion.emotion);
      l.speaker = entry.name.speaker;
      l.sentence = entry.name.sentence_begin;
      l.joints = sh::body::joint_positions(sh::body::standin_body(), l.motion.betas, l.motion.poses, l.motion.trans);
      out.push_back(std::move(l));
    }
    return out;
  }();
  return clips;
}

std::vector<double> percentiles(std::vector<double> v, std::vector<double> ps) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double p : ps) out.push_back(v.empty() ? NAN : v[static_cast<size_t>(p * (v.size() - 1))]);
  return out;
}

TEST(SyntheticCorpus, TinyCorpusPassesTheDataCheck) {
  const Corpus& c = tiny();
  const auto check = sh::datasets::check_beat2_folder(c.dir);
  const json& s = check.report["summary"];
  std::printf("tiny corpus: %s\n", s.dump().c_str());
  for (const auto& p : check.report["problems"]) ADD_FAILURE() << p.dump();
  EXPECT_EQ(check.problems, 0);
  EXPECT_EQ(s["layout"], "beat2");
  EXPECT_EQ(s["motion_clips"], c.result.clips);
  EXPECT_EQ(s["wavs"], c.result.clips);
  EXPECT_EQ(s["paired"], c.result.clips);
  EXPECT_EQ(s["fps"], json::array({30.0}));
  EXPECT_EQ(s["sample_rates"], json::array({16000}));
  EXPECT_EQ(s["emotions"], json({{"neutral", 2}, {"happiness", 2}, {"anger", 2}, {"sadness", 2}}));
  EXPECT_EQ(s["speakers"].size(), 2u);
  EXPECT_EQ(s["splits"]["train"], 8) << "val and test start at a speaker's 6th clip";
  const double minutes = s["motion_seconds"].get<double>() / 60;
  EXPECT_GT(minutes, 0.8);
  EXPECT_LT(minutes, 2.0);
  // Each clip, read back: BEAT2 keys and shapes, the emotion from the sentence id, 16 kHz mono.
  for (const LoadedClip& l : loaded()) {
    EXPECT_EQ(l.motion.poses.cols(), 165) << l.id;
    EXPECT_EQ(l.motion.betas.size(), 300) << l.id;
    EXPECT_EQ(l.motion.expressions.cols(), 100) << l.id;
    EXPECT_EQ(l.motion.fps, 30.0);
    EXPECT_EQ(l.motion.emotion, sh::datasets::emotion_from_sentence(l.sentence)) << l.id;
    EXPECT_EQ(l.audio.sample_rate, 16000);
    EXPECT_TRUE(fs::exists(c.dir / "textgrid" / (l.id + ".TextGrid"))) << l.id;
  }
}

TEST(SyntheticCorpus, GestureStrokesLandOnSpeechOnsets) {
  std::vector<double> dist;
  int clips = 0;
  for (const LoadedClip& l : loaded()) {
    // Onsets found afresh from the written wav, strokes from the written motion.
    const auto onsets = sh::audio::detect_onsets_precise(l.audio.samples, l.audio.sample_rate);
    for (int w : {20, 21}) {
      for (double t : syn::detect_strokes(syn::joint_speed(l.joints, w, 30.0), 30.0)) {
        dist.push_back(syn::nearest_distance(t, onsets.times));
      }
    }
    ++clips;
  }
  const auto p = percentiles(dist, {0.5, 0.75, 0.9});
  std::printf("%zu strokes in %d clips: distance to the nearest onset median %.1f ms, p75 %.1f ms, p90 %.1f ms\n",
              dist.size(), clips, 1000 * p[0], 1000 * p[1], 1000 * p[2]);
  ASSERT_GE(dist.size(), 60u);
  EXPECT_LT(syn::median(dist), 0.050);
}

TEST(SyntheticCorpus, EmotionSetsHandSpeed) {
  std::map<std::string, std::pair<double, int>> speed;
  for (const LoadedClip& l : loaded()) {
    for (int w : {20, 21}) {
      for (double v : syn::joint_speed(l.joints, w, 30.0)) {
        speed[l.emotion].first += v;
        speed[l.emotion].second += 1;
      }
    }
  }
  auto mean = [&](const char* e) { return speed[e].second ? speed[e].first / speed[e].second : 0.0; };
  for (const auto& [e, s] : speed) std::printf("  %-10s mean hand speed %.3f m/s\n", e.c_str(), s.first / s.second);
  const double active = 0.5 * (mean("anger") + mean("happiness"));
  std::printf("anger+happiness %.3f m/s vs sadness %.3f m/s: ratio %.2f\n", active, mean("sadness"),
              active / mean("sadness"));
  ASSERT_GT(mean("sadness"), 0.0);
  EXPECT_GE(active, 1.5 * mean("sadness"));
}

TEST(SyntheticCorpus, SameSentenceTwoSpeakersDifferentRestPoses) {
  const json& clips = tiny().manifest["clips"];
  std::map<std::pair<int, int>, const LoadedClip*> by;  // (speaker, sentence)
  for (const LoadedClip& l : loaded()) by[{l.speaker, l.sentence}] = &l;
  std::map<std::pair<int, int>, std::string> text;
  for (const auto& c : clips) text[{c["speaker"].get<int>(), c["sentence_id"].get<int>()}] = c["transcript"];
  int compared = 0;
  for (const auto& [key, a] : by) {
    if (key.first != 1 || !by.count({2, key.second})) continue;
    const LoadedClip* b = by[{2, key.second}];
    // The same text (the shorter transcript starts the longer: clip lengths differ per voice).
    const std::string& ta = text[{1, key.second}];
    const std::string& tb = text[{2, key.second}];
    const size_t n = std::min(ta.size(), tb.size());
    EXPECT_EQ(ta.substr(0, n), tb.substr(0, n)) << a->id << " vs " << b->id;
    // Frame 0 is rest (no preparation starts before 0.1 s); positions relative to the pelvis.
    auto rel = [](const LoadedClip* c, int j) {
      return Eigen::Vector3d((c->joints.block<1, 3>(0, 3 * j) - c->joints.block<1, 3>(0, 0)).transpose());
    };
    double sum = 0;
    for (int j = 0; j < 55; ++j) sum += (rel(a, j) - rel(b, j)).norm();
    const double lw = (rel(a, 20) - rel(b, 20)).norm(), rw = (rel(a, 21) - rel(b, 21)).norm();
    const double le = (rel(a, 18) - rel(b, 18)).norm(), re = (rel(a, 19) - rel(b, 19)).norm();
    std::printf("sentence %d: %s vs %s rest pose: left wrist %.3f m, right wrist %.3f m, left elbow %.3f m, "
                "right elbow %.3f m, mean over 55 joints %.3f m\n",
                key.second, a->id.c_str(), b->id.c_str(), lw, rw, le, re, sum / 55);
    EXPECT_GT(std::max(lw, rw), 0.10);
    EXPECT_GT(sum / 55, 0.03);
    ++compared;
  }
  EXPECT_EQ(compared, 4);
}

TEST(SyntheticCorpus, MotionIsSmoothWithinRangesAndClearOfTheTorso) {
  int max_w_joint = -1;
  double max_w = 0, max_elbow = 0, max_angle = 0, min_clear = 1e9, max_step = 0, max_foot_slide = 0, max_hand = 0;
  for (const LoadedClip& l : loaded()) {
    const auto r = syn::pose_ranges(l.motion.poses, 30.0);
    if (r.max_angular_speed > max_w) max_w = r.max_angular_speed, max_w_joint = r.max_speed_joint;
    max_elbow = std::max(max_elbow, r.max_elbow);
    max_angle = std::max(max_angle, r.max_angle);
    min_clear = std::min(min_clear, syn::torso_clearance(l.joints).distance);
    for (int t = 1; t < l.motion.frames(); ++t) {
      max_step = std::max(max_step, (l.motion.trans.row(t) - l.motion.trans.row(t - 1)).norm());
    }
    for (int foot : {10, 11}) {
      const auto p = l.joints.middleCols(3 * foot, 3);
      max_foot_slide = std::max(max_foot_slide, (p.colwise().maxCoeff() - p.colwise().minCoeff()).norm());
    }
    for (int w : {20, 21}) {
      const auto v = syn::joint_speed(l.joints, w, 30.0);
      max_hand = std::max(max_hand, *std::max_element(v.begin(), v.end()));
    }
  }
  std::printf("max body angular speed %.2f rad/s (joint %d), max elbow flexion %.2f rad, max joint angle %.2f rad, "
              "max hand speed %.2f m/s, min wrist/elbow distance from the torso axis %.3f m, max root step "
              "%.4f m/frame, max foot travel %.3f m\n",
              max_w, max_w_joint, max_elbow, max_angle, max_hand, min_clear, max_step, max_foot_slide);
  EXPECT_LT(max_w, 15.0);
  EXPECT_LT(max_elbow, 2.55);
  EXPECT_LT(max_angle, 2.6);
  EXPECT_LT(max_hand, 2.5);
  EXPECT_GT(min_clear, 0.12) << "the chest is 0.155 m wide and 0.10 m deep from its axis";
  EXPECT_LT(max_step, 0.01);
  EXPECT_LT(max_foot_slide, 0.03);
}

TEST(SyntheticCorpus, AudioFeaturesHaveOneRowPerMotionFrame) {
  for (const LoadedClip& l : loaded()) {
    const auto f = sh::audio::frame_features(l.audio.samples, l.audio.sample_rate);
    EXPECT_EQ(f.num_frames(), l.motion.frames()) << l.id;
  }
}

TEST(SyntheticCorpus, ToolWritesTheSameBytesAndItsCorpusChecks) {
  const Corpus& c = tiny();
  const fs::path dir = sh::testing::temp_dir("synthetic_tool");
  const fs::path out = dir / "corpus", report = dir / "r.json";
  const auto r = sh::testing::run_tool("socialhumanoid-data", {"synth", "--out", out.string(), "--profile", "tiny",
                                                               "--minutes", "1", "--clip-seconds",
                                                               "7.5", "--speakers", "2", "--seed", std::to_string(kSeed),
                                                               "--threads", "2", "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("data check: 0 problems"), std::string::npos) << r.out;
  const json rep = json::parse(sh::read_file(report));
  EXPECT_EQ(rep["job"], "data");
  EXPECT_EQ(rep["config"]["command"], "synth");
  EXPECT_EQ(rep["metrics"]["check_problems"], 0);
  EXPECT_EQ(rep["outputs"]["clips"], c.result.clips);
  std::printf("tool report metrics: %s\n", rep["metrics"].dump().c_str());

  // Determinism: another process, another thread count, the same seed -> identical bytes.
  const auto mine = sh::testing::list_files(c.dir), theirs = sh::testing::list_files(out);
  ASSERT_EQ(mine.size(), theirs.size());
  size_t bytes = 0;
  for (size_t i = 0; i < mine.size(); ++i) {
    ASSERT_EQ(fs::relative(mine[i], c.dir), fs::relative(theirs[i], out));
    const std::string a = sh::read_file(mine[i]), b = sh::read_file(theirs[i]);
    EXPECT_TRUE(a == b) << fs::relative(mine[i], c.dir) << " differs";
    bytes += a.size();
  }
  std::printf("%zu files, %zu bytes identical across runs\n", mine.size(), bytes);

  // `data check` on it, as a user runs it.
  const auto chk = sh::testing::run_tool("socialhumanoid-data", {"check", out.string()});
  EXPECT_EQ(chk.exit_code, 0) << chk.out << chk.err;
  EXPECT_NE(chk.out.find("problems (0): none"), std::string::npos) << chk.out;

  // A different seed changes the content; a folder the generator did not make is refused.
  syn::ClipSpec spec = syn::plan_corpus({out, 1.0, 2, kSeed, "tiny"}).front();
  const auto a = syn::generate_clip(spec);
  spec.seed = kSeed + 1;
  const auto b = syn::generate_clip(spec);
  EXPECT_NE(a.audio.samples, b.audio.samples);
  const fs::path foreign = dir / "foreign";
  fs::create_directories(foreign);
  sh::write_file_atomic(foreign / "notes.txt", "mine");
  const auto refused = sh::testing::run_tool("socialhumanoid-data", {"synth", "--out", foreign.string(), "--profile", "tiny"});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("not made by the generator"), std::string::npos) << refused.err;
  EXPECT_TRUE(fs::exists(foreign / "notes.txt"));
}

TEST(SyntheticCorpus, TenMinuteClipStaysAligned) {
  syn::ClipSpec spec;
  spec.speaker = syn::make_speakers(1, kSeed).front();
  spec.sentence_id = 73;  // anger: many strokes
  spec.target_s = 600;
  spec.seed = kSeed;
  const syn::GeneratedClip c = syn::generate_clip(spec);
  const int T = c.motion.frames();
  const auto features = sh::audio::frame_features(c.audio.samples, 16000);
  const auto onsets = sh::audio::detect_onsets_precise(c.audio.samples, 16000);
  ASSERT_FALSE(onsets.librosa.frames.empty());
  // The last librosa onset: where the onset feature column peaks near it, in motion frames.
  const int j = onsets.librosa.frames.back();
  const double t_on = j * 512.0 / 16000.0;
  const int k_expect = static_cast<int>(sh::audio::motion_frame_at_sample(j * 512, 16000));
  int k_peak = std::max(0, k_expect - 3);
  for (int k = std::max(0, k_expect - 3); k <= std::min(T - 1, k_expect + 3); ++k) {
    if (features.values(k, sh::audio::kOnset) > features.values(k_peak, sh::audio::kOnset)) k_peak = k;
  }
  // Strokes of the last minute against the onsets: no drift over ten minutes.
  const auto joints = sh::body::joint_positions(sh::body::standin_body(), c.motion.betas, c.motion.poses, c.motion.trans);
  std::vector<double> late;
  for (int w : {20, 21}) {
    for (double t : syn::detect_strokes(syn::joint_speed(joints, w, 30.0), 30.0)) {
      if (t > T / 30.0 - 60) late.push_back(syn::nearest_distance(t, onsets.times));
    }
  }
  std::printf("10-minute clip: %.1f s, %d motion frames, %lld feature frames, %zu librosa onsets; last onset %.3f s "
              "= frame %.2f, onset feature peaks at frame %d; %zu strokes in the last minute, median %.1f ms from "
              "an onset\n",
              c.audio.duration_s(), T, static_cast<long long>(features.num_frames()), onsets.librosa.frames.size(),
              t_on, t_on * 30, k_peak, late.size(), 1000 * syn::median(late));
  EXPECT_GT(c.audio.duration_s(), 590);
  EXPECT_EQ(features.num_frames(), T);
  EXPECT_EQ(T, sh::audio::motion_frame_count(static_cast<int64_t>(c.audio.samples.size()), 16000));
  EXPECT_LE(std::abs(k_peak - t_on * 30), 1.0);
  ASSERT_GE(late.size(), 20u);
  EXPECT_LT(syn::median(late), 1.0 / 30);
}

TEST(SyntheticMeasure, DetectsStrokesAndClearance) {
  // Speed with stops at 1.0 s and 2.0 s after fast movements, a slow drift elsewhere.
  std::vector<double> v;
  for (int f = 0; f < 90; ++f) {
    const double t = f / 30.0;
    double s = 0.05;
    for (double hit : {1.0, 2.0}) {
      const double u = (hit - t) / 0.4;
      if (u >= 0 && u <= 1) s = 6 * u * (1 - u);
    }
    v.push_back(s);
  }
  const auto strokes = syn::detect_strokes(v, 30.0);
  ASSERT_EQ(strokes.size(), 2u);
  EXPECT_NEAR(strokes[0], 1.0, 1.0 / 30);
  EXPECT_NEAR(strokes[1], 2.0, 1.0 / 30);
  EXPECT_NEAR(syn::nearest_distance(1.4, {1.0, 2.0}), 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(syn::median({3, 1, 2, 10}), 2.5);

  sh::motion::RowMatrixXd j = sh::motion::RowMatrixXd::Zero(1, 165);
  j(0, 3 * 12 + 1) = 0.6;  // neck 0.6 m above the pelvis
  j(0, 3 * 20 + 0) = 0.2;  // left wrist 0.2 m to the side at 0.3 m height
  j(0, 3 * 20 + 1) = 0.3;
  j(0, 3 * 21 + 2) = 0.05;  // right wrist 5 cm in front of the axis: inside the torso
  j(0, 3 * 21 + 1) = 0.4;
  j(0, 3 * 18 + 1) = 0.9;  // elbows above the neck: not counted
  j(0, 3 * 19 + 1) = 0.9;
  const auto c = syn::torso_clearance(j);
  EXPECT_EQ(c.joint, 21);
  EXPECT_NEAR(c.distance, 0.05, 1e-12);
}

TEST(SyntheticMeasure, MotionStatsOfAKnownMovement) {
  // 3 s at 30 fps: the left wrist (and its hand) moves along x at 0.6 m/s for the first 1.5 s,
  // then stops; everything else is still.
  const int T = 90;
  sh::motion::RowMatrixXd j = sh::motion::RowMatrixXd::Zero(T, 165);
  for (int t = 0; t < T; ++t) {
    const double x = 0.6 * std::min(t, 45) / 30.0;
    j(t, 3 * 20) = x;
    for (int k = 25; k < 40; ++k) j(t, 3 * k) = x;
  }
  const syn::MotionStats s = syn::motion_stats(j, 30.0);
  EXPECT_EQ(s.frames, T);
  EXPECT_NEAR(s.wrist_speed, 0.5 * 0.6 * 45.0 / 89.0, 1e-9);      // mean of the two wrists
  EXPECT_NEAR(s.finger_speed, 0.5 * 0.6 * 45.0 / 89.0, 1e-9);     // 15 of the 30 finger joints
  EXPECT_DOUBLE_EQ(s.elbow_speed, 0.0);
  // Frames 45.. are still (central differences: frame 45 still sees the last step).
  EXPECT_NEAR(s.still_fraction, 44.0 / 90.0, 1e-12);
  EXPECT_EQ(s.holds, 1);
  EXPECT_NEAR(s.hold_median_s, 44.0 / 30.0, 1e-12);
  EXPECT_EQ(s.strokes_per_s, 0.0);  // no speed minimum after a peak: the hand stops and stays
  // The evaluation's L1 diversity of the same joints.
  EXPECT_NEAR(s.l1_diversity, sh::eval::l1_diversity({sh::eval::l1_diversity_clip(j)}), 1e-9);
  EXPECT_GT(s.l1_diversity, 0.0);
  // Pooling weighs clips by their frames.
  const syn::MotionStats still = syn::motion_stats(sh::motion::RowMatrixXd::Zero(30, 165), 30.0);
  const syn::MotionStats p = syn::pool_stats({s, still});
  EXPECT_EQ(p.frames, 120);
  EXPECT_NEAR(p.wrist_speed, s.wrist_speed * 90.0 / 120.0, 1e-12);
  EXPECT_NEAR(p.still_fraction, (44.0 + 30.0) / 120.0, 1e-12);
}

TEST(SyntheticStyles, SpeakersAndTemplates) {
  const auto s = syn::make_speakers(30, 1);
  for (size_t i = 0; i < s.size(); ++i) {
    EXPECT_TRUE(sh::speech::has_voice(s[i].voice)) << s[i].voice;
    for (size_t k = 0; k < i; ++k) {
      EXPECT_NE(s[i].voice, s[k].voice);
      EXPECT_NE(s[i].name, s[k].name);
    }
  }
  EXPECT_NE(s[0].rest, s[1].rest);
  EXPECT_NE(s[0].handedness, s[1].handedness);
  EXPECT_THROW(syn::make_speakers(31, 1), sh::Error);
  EXPECT_THROW(syn::sentence_text(119, 0, 1), sh::Error);
  EXPECT_EQ(syn::sentence_text(5, 2, 9), syn::sentence_text(5, 2, 9));
  EXPECT_THROW(syn::profile_defaults("huge"), sh::Error);
  // The i-th clip of every speaker reads the same sentence id; all eight emotions come early.
  const auto plan = syn::plan_corpus({"/tmp/x", 16 * 7.5 / 60.0, 2, 1, "tiny"});
  ASSERT_EQ(plan.size(), 16u);
  std::map<int, int> emotions;
  for (size_t i = 0; i + 1 < plan.size(); i += 2) {
    EXPECT_EQ(plan[i].sentence_id, plan[i + 1].sentence_id);
    EXPECT_NE(plan[i].speaker.id, plan[i + 1].speaker.id);
    emotions[sh::datasets::emotion_from_sentence(plan[i].sentence_id)]++;
  }
  EXPECT_EQ(emotions.size(), 8u);
}

TEST(SyntheticCorpus, HeldOutClipsHaveATrainClipOfTheirSpeakerAndEmotion) {
  // The tiny profile's default corpus: 120 clips of 7.5 s, 7-8 per speaker and emotion.
  syn::CorpusOptions o;
  o.out = sh::testing::temp_dir("synthetic_splits") / "corpus";
  o.profile = "tiny";
  const auto pd = syn::profile_defaults("tiny");
  o.minutes = pd.minutes;
  o.speakers = pd.speakers;
  o.seed = 2;
  const auto result = syn::generate_corpus(o);
  std::set<std::pair<int, std::string>> train;
  std::map<std::string, int> count;
  for (const auto& c : result.report["clips"]) {
    ++count[c["split"].get<std::string>()];
    if (c["split"] == "train") train.insert({c["speaker"].get<int>(), c["emotion"].get<std::string>()});
  }
  EXPECT_EQ(result.clips, 120);
  EXPECT_EQ(count["val"], 13);
  EXPECT_EQ(count["test"], 13);
  EXPECT_EQ(train.size(), 16u) << "every speaker has a train clip of every emotion";
  for (const auto& c : result.report["clips"]) {
    if (c["split"] == "train") continue;
    EXPECT_TRUE(train.count({c["speaker"].get<int>(), c["emotion"].get<std::string>()})) << c["id"];
  }
}

}  // namespace
