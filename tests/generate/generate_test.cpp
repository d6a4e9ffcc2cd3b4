// The generator's training run (resume equals an uninterrupted run, bad configs refused) and
// the streaming generator (streaming equals the whole clip, deterministic, emotion matters,
// clear errors), on a small synthetic corpus with real espeak-ng speech and tiny models.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/body/forward.h"
#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/benchmark.h"
#include "sh/eval/emotion.h"
#include "sh/generate/continuity.h"
#include "sh/generate/generator.h"
#include "sh/io/wav.h"
#include "sh/motion/frame333.h"
#include "sh/nn/precision.h"
#include "sh/nn/rvq_config.h"
#include "sh/nn/train.h"
#include "sh/nn/tokenizer.h"
#include "sh/nn/train_gen.h"
#include "sh/synthetic/corpus.h"
#include "sh/testing/testing.h"

namespace sh::generate {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Fixture {
  fs::path corpus, rvq, gen;
};

// 16 clips of 4 s (2 speakers x 8 emotions), a tiny tokenizer and a tiny generator.
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture k;
    const fs::path root = sh::testing::temp_dir("generate_fixture");
    k.corpus = root / "corpus";
    synthetic::CorpusOptions co;
    co.out = k.corpus;
    co.profile = "tiny";
    co.speakers = 2;
    co.clip_s = 4.0;
    co.minutes = 16 * 4.0 / 60.0;
    co.seed = 5;
    synthetic::generate_corpus(co);
    nn::TrainRvqOptions ro;
    ro.data = k.corpus;
    ro.out = root / "rvq";
    ro.config = nn::resolve_rvq_config("", {"train.max_steps=60", "train.seed=2"}, "tiny");
    ro.show_progress = false;
    nn::train_rvq(ro);
    k.rvq = ro.out;
    nn::TrainGenOptions go;
    go.data = k.corpus;
    go.rvq = k.rvq;
    go.out = root / "gen";
    go.config = nn::resolve_gen_config("", {"train.max_steps=30", "train.seed=4"}, "tiny");
    go.show_progress = false;
    nn::train_gen(go);
    k.gen = go.out;
    return k;
  }();
  return f;
}

std::vector<float> speech(const std::string& id) {
  return io::read_wav_16k(fixture().corpus / "wave16k" / (id + ".wav")).samples;
}

struct Crash : std::runtime_error {
  Crash() : std::runtime_error("simulated crash") {}
};

TEST(TrainGen, ResumedAfterACrashItsLossesEqualAnUninterruptedRun) {
  const Fixture& f = fixture();
  const fs::path root = sh::testing::temp_dir("train_gen_resume");
  nn::TrainGenOptions a;
  a.data = f.corpus;
  a.rvq = f.rvq;
  a.out = root / "a";
  a.config = nn::resolve_gen_config("", {"train.max_steps=8", "train.checkpoint_every=3", "train.seed=9",
                                         "train.ema_decay=0.9"},
                                    "tiny");
  a.show_progress = false;
  const nn::TrainGenResult full = nn::train_gen(a);
  ASSERT_EQ(full.steps.size(), 8u);
  nn::TrainGenOptions b = a;
  b.out = root / "b";
  b.on_step = [](int64_t step, const std::map<std::string, double>&) {
    if (step == 5) throw Crash();
  };
  EXPECT_THROW(nn::train_gen(b), Crash);
  b.on_step = nullptr;
  b.rvq.clear();  // a resumed run uses its own copy of the tokenizer
  const nn::TrainGenResult resumed = nn::train_gen(b);
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.start_step, 3);
  ASSERT_EQ(resumed.steps.size(), 5u);
  for (size_t i = 0; i < resumed.steps.size(); ++i) {
    for (const auto& [key, value] : full.steps[i + 3]) {
      if (key == "windows_per_s" || key == "elapsed_s") continue;
      if (std::isnan(value)) continue;
      EXPECT_EQ(resumed.steps[i].at(key), value) << key << " at step " << full.steps[i + 3].at("step");
    }
  }
  // Another model size on the same run is refused, naming the checkpoint and the key.
  nn::TrainGenOptions c = a;
  c.out = b.out;
  c.config = nn::resolve_gen_config("", {"train.max_steps=10", "model.d_model=48", "train.seed=9"}, "tiny");
  try {
    nn::train_gen(c);
    FAIL() << "expected a config mismatch error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), (b.out / "checkpoint.pt").string());
    EXPECT_NE(e.problem().find("model.d_model"), std::string::npos) << e.problem();
  }
}

TEST(TrainGen, InitGrowsTheEmotionTableForAffectMoCapsEnthusiasm) {
  const Fixture& f = fixture();
  const fs::path root = sh::testing::temp_dir("train_gen_grow");
  // One clip of the corpus under an enthusiasm name (sentence 119, past BEAT2's eight emotions).
  const datasets::Beat2Folder corpus = datasets::scan_beat2(f.corpus);
  const datasets::ClipEntry& clip = corpus.clips.front();
  const std::string id = std::to_string(clip.name.speaker) + "_" + clip.name.speaker_name + "_0_119_119";
  fs::create_directories(root / "data" / "smplxflame_30");
  fs::create_directories(root / "data" / "wave16k");
  fs::copy_file(clip.motion, root / "data" / "smplxflame_30" / (id + ".npz"));
  fs::copy_file(clip.audio, root / "data" / "wave16k" / (id + ".wav"));
  write_file_atomic(root / "data" / "train_test_split.csv", "id,type\n" + id + ",train\n");
  nn::TrainGenOptions o;
  o.data = root / "data";
  o.rvq = f.rvq;
  o.init = f.gen;
  o.out = root / "gen";
  o.show_progress = false;
  // The init model knows BEAT2's eight; an 8-emotion fine-tune cannot take label 8.
  o.config = nn::resolve_gen_config("", {"train.max_steps=2", "train.seed=4"}, "tiny");
  EXPECT_SH_ERROR(nn::train_gen(o), "enthusiasm", "model.num_emotions=9");
  o.out = root / "gen9";
  o.config = nn::resolve_gen_config("", {"train.max_steps=2", "train.seed=4", "model.num_emotions=9"}, "tiny");
  nn::train_gen(o);
  const json report = json::parse(read_file(o.out / "report.json"));
  EXPECT_EQ(report["inputs"]["init_emotions"], 8);
  EXPECT_EQ(report["metrics"]["end_step"], 2);
  // The grown model generates the new label.
  const Generator g = Generator::load(o.out);
  const std::vector<std::string> names = g.emotions();
  EXPECT_NE(std::find(names.begin(), names.end(), "enthusiasm"), names.end());
}

// A tiny generator trained briefly on the fixture's corpus and tokenizer with config overrides.
fs::path train_variant(const std::string& name, std::vector<std::string> overrides) {
  nn::TrainGenOptions o;
  o.data = fixture().corpus;
  o.rvq = fixture().rvq;
  o.out = sh::testing::temp_dir(name) / "gen";
  o.show_progress = false;
  overrides.push_back("train.seed=4");
  o.config = nn::resolve_gen_config("", overrides, "tiny");
  nn::train_gen(o);
  return o.out;
}

// The paper's audio path (model.audio_input=wav): 16 kHz amplitude and onset channels through the
// strided encoder train, and the run's generator streams in chunks exactly as it generates the
// whole clip, with the speech mattering.
TEST(TrainGen, TheWavAudioPathTrainsAndGenerates) {
  const Generator g = Generator::load(train_variant("train_gen_wav", {"train.max_steps=6", "model.audio_input=wav"}));
  const std::vector<float> samples = speech("1_alex_0_73_73");
  GenerateOptions go;
  go.emotion = "anger";
  go.speaker = 1;
  const ClipResult whole = generate_clip(g, samples, go);
  ASSERT_EQ(whole.frames.rows(), static_cast<int64_t>(samples.size()) * 30 / 16000);
  EXPECT_TRUE(whole.frames.allFinite());
  Stream s(g, go);
  motion::RowMatrixXd streamed(whole.frames.rows(), motion::kFrameDims);
  const auto take = [&](const std::vector<MotionWindow>& ws) {
    for (const auto& w : ws) streamed.middleRows(w.first_frame, w.frames.rows()) = w.frames;
  };
  for (size_t pos = 0; pos < samples.size(); pos += 3000) {
    s.push_audio(samples.data() + pos, std::min<size_t>(3000, samples.size() - pos));
    take(s.pull());
  }
  take(s.finish());
  EXPECT_EQ((streamed - whole.frames).cwiseAbs().maxCoeff(), 0.0);
  std::vector<float> quiet(samples.size(), 0.0f);
  EXPECT_GT((generate_clip(g, quiet, go).frames - whole.frames).cwiseAbs().maxCoeff(), 1e-4) << "the speech matters";
}

// data.latent_scale: the run's copy of the tokenizer carries the new scale, so its latents are
// the original's times old / new, from the same weights.
TEST(TrainGen, LatentScaleIsWrittenIntoTheRunsTokenizer) {
  const Fixture& f = fixture();
  const fs::path run = train_variant("train_gen_scale", {"train.max_steps=2", "data.latent_scale=1.25"});
  const nn::RvqTokenizer original = nn::RvqTokenizer::load(f.rvq / "checkpoint.pt");
  const nn::RvqTokenizer copy = nn::RvqTokenizer::load(run / "rvq.pt");
  EXPECT_DOUBLE_EQ(copy.config().model.latent_scale, 1.25);
  const datasets::Beat2Folder corpus = datasets::scan_beat2(f.corpus);
  const motion::Clip clip = datasets::read_beat2_npz(corpus.clips.front().motion);
  const motion::RowMatrixXd frames = motion::encode_frames(clip.poses, clip.trans);
  const auto a = original.encode(frames).parts.front().latent, b = copy.encode(frames).parts.front().latent;
  const double ratio = original.config().model.latent_scale / 1.25;
  EXPECT_LT((b - ratio * a).cwiseAbs().maxCoeff(), 1e-4 * (1 + a.cwiseAbs().maxCoeff()));
  EXPECT_GT(a.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(TrainGen, RefusesBadInput) {
  const Fixture& f = fixture();
  const fs::path root = sh::testing::temp_dir("train_gen_bad");
  nn::TrainGenOptions o;
  o.data = f.corpus;
  o.rvq = f.rvq;
  o.out = root / "a";
  o.show_progress = false;
  o.config = nn::resolve_gen_config("", {"train.max_steps=1"}, "tiny");
  o.config["model"]["latent_dim"] = 99;  // the tokenizer's is 16
  EXPECT_SH_ERROR(nn::train_gen(o), "config", "latent_dim");
  o.config = nn::resolve_gen_config("", {"train.max_steps=1"}, "tiny");
  o.config["train"]["batch"] = 3;
  EXPECT_SH_ERROR(nn::train_gen(o), "config", "unknown key 'train.batch'");
  o.config = nn::resolve_gen_config("", {"train.max_steps=1"}, "tiny");
  o.rvq = root / "no-such-run";
  EXPECT_THROW(nn::train_gen(o), Error);
  EXPECT_FALSE(fs::exists(o.out / "checkpoint.pt"));
  // A truncated generator checkpoint is refused by the loader, naming the file.
  const fs::path bad = root / "bad";
  fs::create_directories(bad);
  const std::string bytes = read_file(f.gen / "checkpoint.pt");
  write_file_atomic(bad / "checkpoint.pt", bytes.substr(0, bytes.size() / 2));
  fs::copy_file(f.gen / "rvq.pt", bad / "rvq.pt");
  EXPECT_SH_ERROR(Generator::load(bad), (bad / "checkpoint.pt").string(), "not a readable checkpoint");
  // An RVQ checkpoint is not a generator.
  EXPECT_SH_ERROR(Generator::load(f.rvq / "checkpoint.pt"), (f.rvq / "checkpoint.pt").string(), "format");
}

// Speech shorter than one motion frame (or none) ends with no motion and no error: the
// decoders were never fed and have nothing to give; a second finish is a logic error.
TEST(Generate, AudioShorterThanAFrameGivesNoMotion) {
  const Generator g = Generator::load(fixture().gen);
  GenerateOptions o;
  Stream s(g, o);
  const std::vector<float> few(300, 0.01f);
  s.push_audio(few.data(), few.size());
  std::vector<MotionWindow> windows;
  EXPECT_NO_THROW(windows = s.finish());
  int64_t frames = 0;
  for (const auto& w : windows) frames += w.frames.rows();
  EXPECT_EQ(frames, 0);
  EXPECT_EQ(s.frames_out(), 0);
  EXPECT_THROW(s.finish(), std::logic_error);
  Stream empty(g, o);
  EXPECT_TRUE(empty.finish().empty());
  EXPECT_EQ(generate_clip(g, few, o).frames.rows(), 0);
}

TEST(Generate, StreamingInChunksEqualsTheWholeClip) {
  const Generator g = Generator::load(fixture().gen);
  const std::vector<float> samples = speech("1_alex_0_73_73");
  GenerateOptions o;
  o.emotion = "anger";
  o.speaker = 1;
  o.seed = 3;
  const ClipResult whole = generate_clip(g, samples, o);
  const int64_t frames = static_cast<int64_t>(samples.size()) * 30 / 16000;
  ASSERT_EQ(whole.frames.rows(), frames);
  EXPECT_TRUE(whole.frames.allFinite());
  EXPECT_GT(whole.stats.windows, 3);

  Stream s(g, o);
  std::mt19937 rng(1);
  motion::RowMatrixXd streamed(frames, motion::kFrameDims);
  int64_t filled = 0;
  size_t pos = 0;
  auto take = [&](const std::vector<MotionWindow>& ws) {
    for (const auto& w : ws) {
      ASSERT_EQ(w.first_frame, filled) << "windows come in order, without gaps";
      streamed.middleRows(w.first_frame, w.frames.rows()) = w.frames;
      filled += w.frames.rows();
    }
  };
  int pulls_with_motion = 0;
  while (pos < samples.size()) {
    const size_t n = std::min(samples.size() - pos, size_t(std::uniform_int_distribution<int>(100, 4000)(rng)));
    s.push_audio(samples.data() + pos, n);
    pos += n;
    const auto ws = s.pull();
    pulls_with_motion += !ws.empty();
    take(ws);
  }
  take(s.finish());
  EXPECT_EQ(filled, frames);
  EXPECT_GT(pulls_with_motion, 1) << "motion arrives while the speech does";
  EXPECT_EQ((streamed - whole.frames).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Generate, DeterministicForASeedAndTheConditionMatters) {
  const Generator g = Generator::load(fixture().gen);
  const std::vector<float> samples = speech("2_bea_0_81_81");
  GenerateOptions o;
  o.emotion = "sadness";
  o.seed = 1;
  const auto a = generate_clip(g, samples, o).frames;
  const auto b = generate_clip(g, samples, o).frames;
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  GenerateOptions other_seed = o;
  other_seed.seed = 2;
  EXPECT_GT((generate_clip(g, samples, other_seed).frames - a).cwiseAbs().maxCoeff(), 1e-4);
  GenerateOptions angry = o;
  angry.emotion = "anger";
  EXPECT_GT((generate_clip(g, samples, angry).frames - a).cwiseAbs().maxCoeff(), 1e-4);
  // Every sampler of flow.h runs through the same stream.
  for (const char* method : {"meanflow_steps", "euler", "shortcut"}) {
    GenerateOptions m = o;
    m.method = method;
    m.steps = 2;
    const ClipResult r = generate_clip(g, samples, m);
    EXPECT_TRUE(r.frames.allFinite()) << method;
    EXPECT_EQ(r.stats.nfe, 2 * r.stats.windows) << method;
  }
}

// The seam cross-fade: the first B new tokens ramp from the seed's last token to the
// denoiser's own, and nothing before a window's new tokens changes.
TEST(Generate, SeamBlendRampsTheFirstNewTokensFromTheSeed) {
  motion::RowMatrixXf z = motion::RowMatrixXf::Constant(6, 2, 9.0f);
  const Eigen::RowVectorXf last = Eigen::RowVectorXf::Constant(2, 3.0f);
  blend_seam_tokens(z, 2, last, 2);
  EXPECT_FLOAT_EQ(z(1, 0), 9.0f);                                   // before the seam: kept
  EXPECT_FLOAT_EQ(z(2, 0), 3.0f + (9.0f - 3.0f) / 9.0f);           // 1/9 new
  EXPECT_FLOAT_EQ(z(3, 1), 3.0f + 4.0f * (9.0f - 3.0f) / 9.0f);    // 4/9 new
  EXPECT_FLOAT_EQ(z(4, 0), 9.0f);                                   // after the ramp: kept
  blend_seam_tokens(z, 5, last, 4);                                 // clipped at the last row
  EXPECT_FLOAT_EQ(z(5, 0), 3.0f + (9.0f - 3.0f) / 25.0f);

  // In the stream it changes the motion from the first join on.
  const Generator g = Generator::load(fixture().gen);
  const std::vector<float> samples = speech("1_alex_0_73_73");
  GenerateOptions o;
  o.emotion = "anger";
  o.seam_blend_tokens = 0;
  const auto plain = generate_clip(g, samples, o).frames;
  o.seam_blend_tokens = 2;
  const auto blended = generate_clip(g, samples, o).frames;
  ASSERT_EQ(plain.rows(), blended.rows());
  const int join = g.window_frames();  // window 1's first new frame: hop + seed span
  ASSERT_GT(plain.rows(), join + 8);
  EXPECT_GT((plain.middleRows(join, 8) - blended.middleRows(join, 8)).cwiseAbs().maxCoeff(), 1e-5);
}

// Mean and worst joint-position difference (m) through FK between two motions of one length.
std::pair<double, double> joint_difference(const motion::RowMatrixXd& a, const motion::RowMatrixXd& b) {
  const auto joints = [](const motion::RowMatrixXd& frames) {
    const motion::DecodedFrames d = motion::decode_frames(frames);
    return body::joint_positions(body::standin_body(), Eigen::VectorXd::Zero(10), d.poses,
                                 motion::RowMatrixXd::Zero(d.poses.rows(), 3));
  };
  const motion::RowMatrixXd ja = joints(a), jb = joints(b);
  double sum = 0, worst = 0;
  for (Eigen::Index t = 0; t < ja.rows(); ++t) {
    for (Eigen::Index j = 0; j < ja.cols() / 3; ++j) {
      const double e = (ja.row(t).segment<3>(3 * j) - jb.row(t).segment<3>(3 * j)).norm();
      sum += e;
      worst = std::max(worst, e);
    }
  }
  return {sum / double(ja.rows() * (ja.cols() / 3)), worst};
}

// A reduced precision gives the fp32 motion up to rounding where this CPU runs it (joint
// positions through FK within a few centimetres, the same length and windows), and where it
// does not, the clear refusal that names the missing features and a precision that works.
void expect_fp32_motion_or_refusal(const std::string& precision, double max_mean_mm) {
  const nn::PrecisionSupport support = [&] {
    for (const auto& p : nn::precision_support())
      if (p.name == precision) return p;
    throw std::logic_error("no precision " + precision);
  }();
  if (!support.usable) {
    std::printf("%s cannot run on this CPU (%s): the refusal is what is tested\n", precision.c_str(),
                support.detail.c_str());
    EXPECT_SH_ERROR(Generator::load(fixture().gen, "cpu", precision), "--precision", "Use --precision fp32");
    return;
  }
  const std::vector<float> samples = speech("2_bea_0_81_81");
  GenerateOptions o;
  o.emotion = "happiness";
  const ClipResult a = generate_clip(Generator::load(fixture().gen), samples, o);
  const Generator reduced = Generator::load(fixture().gen, "cpu", precision);
  EXPECT_EQ(reduced.describe()["precision"], precision);
  const ClipResult b = generate_clip(reduced, samples, o);
  ASSERT_EQ(a.frames.rows(), b.frames.rows());
  EXPECT_EQ(a.stats.windows, b.stats.windows);
  const auto [mean, worst] = joint_difference(a.frames, b.frames);
  std::printf("%s against fp32 (%s): mean joint difference %.2f mm, worst %.1f mm over %lld frames\n",
              precision.c_str(), support.detail.c_str(), 1e3 * mean, 1e3 * worst,
              static_cast<long long>(a.frames.rows()));
  EXPECT_LT(1e3 * mean, max_mean_mm);
  EXPECT_GT(mean, 0.0) << precision << " should round somewhere";
}

TEST(Generate, Bfloat16GivesTheFp32MotionUpToRoundingOrIsRefusedClearly) {
  expect_fp32_motion_or_refusal("bf16", 20.0);
  EXPECT_SH_ERROR(Generator::load(fixture().gen, "cpu", "fp16"), "--precision", "fp32, bf16, int8");
}

TEST(Generate, Int8GivesTheFp32MotionUpToQuantisationOrIsRefusedClearly) {
  expect_fp32_motion_or_refusal("int8", 20.0);
}

double rss_mb() {
  long pages = 0, resident = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  std::fclose(f);
  return resident * 4096.0 / (1024.0 * 1024.0);
}

// The meter on a made stream: the right elbow turning at a constant rate, one join with a jump.
TEST(Continuity, FindsTheJoinThatJumpsAndCountsJoinsAboveTheInsideP99) {
  const int hop = 112, seed_frames = 16, frames = seed_frames + 4 * hop + 10;
  motion::RowMatrixXd poses = motion::RowMatrixXd::Zero(frames, 165), trans = motion::RowMatrixXd::Zero(frames, 3);
  for (int t = 0; t < frames; ++t) poses(t, 19 * 3 + 2) = 0.01 * t + (t >= seed_frames + 2 * hop ? 0.2 : 0.0);
  ContinuityMeter meter(body::standin_body(), hop, seed_frames);
  MotionWindow w;
  w.frames = motion::encode_frames(poses, trans);
  meter.add(w);
  const ContinuityResult r = meter.result();
  EXPECT_EQ(r.joins, 4);  // frames 128, 240, 352, 464
  EXPECT_EQ(r.worst_join_frame, seed_frames + 2 * hop);
  EXPECT_EQ(r.joins_above_p99, 1);
  EXPECT_GT(r.worst_join_speed, 10 * r.p99_inside);
  EXPECT_NEAR(r.mean_inside, r.p99_inside, 1e-3 * r.p99_inside);  // every other step alike
}

TEST(Generate, TenMinutesOfSpeechStreamContinuouslyInFlatMemory) {
  // Ten minutes of the corpus' speech end to end, fed in 0.5 s chunks; the motion is measured
  // as it comes (seams against in-window speeds) and not kept.
  const Generator g = Generator::load(fixture().gen);
  std::vector<float> clipped;
  for (const auto& e : datasets::scan_beat2(fixture().corpus).clips) {
    const auto a = io::read_wav_16k(e.audio).samples;
    clipped.insert(clipped.end(), a.begin(), a.end());
  }
  const size_t total = 600 * 16000;
  GenerateOptions o;
  o.emotion = "happiness";
  Stream s(g, o);
  const int hop = g.window_frames() - g.seed_frames();
  ContinuityMeter meter(body::standin_body(), hop, g.seed_frames());
  std::vector<float> chunk(8000);
  double rss_after_minute = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t pos = 0; pos < total; pos += chunk.size()) {
    for (size_t k = 0; k < chunk.size(); ++k) chunk[k] = clipped[(pos + k) % clipped.size()];
    s.push_audio(chunk.data(), chunk.size());
    for (const auto& w : s.pull()) meter.add(w);
    if (rss_after_minute == 0 && pos >= 60 * 16000) rss_after_minute = rss_mb();
  }
  for (const auto& w : s.finish()) meter.add(w);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rss_end = rss_mb();
  const ContinuityResult r = meter.result();
  std::printf("10 min of speech: %lld frames, %d windows; worst window join %.3f m/s at frame %lld (%d joins, %d above "
              "the p99), "
              "worst decode seam %.3f m/s at frame %lld (%d chunks); other steps p99 %.3f m/s (max %.3f, mean %.3f); "
              "RSS %.1f MB after 1 min, %.1f MB at the end; %.1f s, %.1fx real time\n",
              static_cast<long long>(s.frames_out()), s.stats().windows, r.worst_join_speed,
              static_cast<long long>(r.worst_join_frame), r.joins, r.joins_above_p99, r.worst_chunk_speed,
              static_cast<long long>(r.worst_chunk_frame), r.chunks, r.p99_inside, r.max_inside, r.mean_inside,
              rss_after_minute, rss_end, seconds, 600.0 / seconds);
  EXPECT_EQ(s.frames_out(), 18000);
  EXPECT_GT(r.chunks, 100);
  // That decoding in chunks adds no seam is exact (DecoderStream.ChunksOfAnySizeEqualOneForwardOfTheWholeSequence);
  // whether the denoiser continues its seed smoothly (the joins) is the trained model's
  // property: this test's model trained for 30 steps. docs/generation.md has a trained one's.
  EXPECT_LT(rss_end - rss_after_minute, 8.0) << "the stream keeps only what later windows need";
}

TEST(Generate, AnExportedRunGeneratesTheSameMotionAndIsSmaller) {
  const fs::path out = sh::testing::temp_dir("generate_export") / "run";
  nn::export_gen_run(fixture().gen, out);
  EXPECT_LT(fs::file_size(out / "checkpoint.pt"), fs::file_size(fixture().gen / "checkpoint.pt") / 2);
  EXPECT_LT(fs::file_size(out / "rvq.pt"), fs::file_size(fixture().gen / "rvq.pt") / 2);
  const std::vector<float> samples = speech("1_alex_0_81_81");
  GenerateOptions o;
  o.emotion = "sadness";
  const auto a = generate_clip(Generator::load(fixture().gen), samples, o).frames;
  const auto b = generate_clip(Generator::load(out), samples, o).frames;
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Generate, UnknownEmotionOrSpeakerNamesTheValidOnes) {
  const Generator g = Generator::load(fixture().gen);
  GenerateOptions o;
  o.emotion = "angry";
  EXPECT_SH_ERROR(Stream(g, o), "--emotion", "valid: neutral, happiness, anger");
  o.emotion = "Anger";  // case does not matter
  EXPECT_NO_THROW(Stream(g, o));
  o.speaker = 31;
  EXPECT_SH_ERROR(Stream(g, o), "--speaker", "valid: 1-30");
}

TEST(GenerateTool, WritesABeat2NpzAndAReport) {
  const Fixture& f = fixture();
  const fs::path out = sh::testing::temp_dir("generate_tool");
  const fs::path wav = f.corpus / "wave16k" / "1_alex_0_1_1.wav";
  auto r = sh::testing::run_tool("socialhumanoid-generate",
                                 {"--model", f.gen.string(), "--audio", wav.string(), "--emotion", "happiness",
                                  "--speaker", "1", "--out", (out / "m.npz").string(), "--report",
                                  (out / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json rep = json::parse(read_file(out / "r.json"));
  EXPECT_EQ(rep["metrics"]["frames"].get<int64_t>(), int64_t(io::read_wav_16k(wav).samples.size()) * 30 / 16000);
  EXPECT_GT(rep["metrics"]["real_time_factor"].get<double>(), 1.0);
  r = sh::testing::run_tool("socialhumanoid-generate", {"--model", f.gen.string(), "--audio", wav.string(),
                                                        "--emotion", "bored", "--out", (out / "x.npz").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown emotion 'bored'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "x.npz"));
}

// The path of a CPU without AVX-512, forced on any machine: with oneDNN capped at AVX2 (as its
// ONEDNN_MAX_CPU_ISA does) --precision bf16 is refused before anything is written, naming the
// missing features and the precisions that work, and int8 runs on oneDNN's AVX2 kernels.
TEST(GenerateTool, OnAnAvx2CpuRefusesBf16ClearlyAndRunsInt8) {
  const Fixture& f = fixture();
  const fs::path out = sh::testing::temp_dir("generate_tool_avx2");
  const fs::path wav = f.corpus / "wave16k" / "1_alex_0_1_1.wav";
  const char* before = std::getenv("ONEDNN_MAX_CPU_ISA");
  const std::string saved = before ? before : "";
  setenv("ONEDNN_MAX_CPU_ISA", "AVX2", 1);
  auto r = sh::testing::run_tool("socialhumanoid-generate", {"--model", f.gen.string(), "--audio", wav.string(),
                                                             "--precision", "bf16", "--out", (out / "b.npz").string(),
                                                             "--report", (out / "b.json").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("--precision: bf16 cannot run here: it needs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("needs AVX512BW, AVX512VL, AVX512DQ"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ONEDNN_MAX_CPU_ISA=AVX2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Use --precision fp32 or int8"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "b.npz"));
  EXPECT_FALSE(fs::exists(out / "b.json"));
  r = sh::testing::run_tool("socialhumanoid-generate", {"--model", f.gen.string(), "--audio", wav.string(),
                                                        "--precision", "int8", "--out", (out / "i.npz").string(),
                                                        "--report", (out / "i.json").string()});
  if (saved.empty()) unsetenv("ONEDNN_MAX_CPU_ISA"); else setenv("ONEDNN_MAX_CPU_ISA", saved.c_str(), 1);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json rep = json::parse(read_file(out / "i.json"));
  EXPECT_EQ(rep["machine"]["onednn_max_cpu_isa"], "AVX2");
  const auto features = rep["machine"]["cpu_features"].get<std::vector<std::string>>();
  EXPECT_EQ(std::count(features.begin(), features.end(), "AVX512F"), 0);
  EXPECT_EQ(rep["metrics"]["frames"].get<int64_t>(), int64_t(io::read_wav_16k(wav).samples.size()) * 30 / 16000);
}

// The shipped generator (models/demo) gives the asked emotion for the same speech: a held-out
// sentence of the tiny corpus it was trained on (the first test clip, chosen before looking at
// the results), generated with each of the 8 emotions, is named as asked by the motion-only
// classifier trained on the corpus' train split in at least 6 of 8 cases (issue 19).
TEST(ShippedModel, OneSentenceInTheEightEmotionsIsNamedAsAskedSixTimesOrMore) {
  const fs::path root = sh::testing::temp_dir("shipped_model");
  synthetic::CorpusOptions co;
  co.out = root / "corpus";
  co.profile = "tiny";
  co.seed = 1;
  synthetic::generate_corpus(co);
  const datasets::Beat2Folder folder = datasets::scan_beat2(co.out);
  const body::BodyModel& body = body::standin_body();
  const eval::EmotionClassifier classifier = eval::train_emotion_classifier(folder, "train", body);
  const datasets::ClipEntry* clip = nullptr;
  for (const auto& c : folder.clips) {
    if (c.split == "test") {
      clip = &c;
      break;
    }
  }
  ASSERT_NE(clip, nullptr);
  const std::vector<float> samples = io::read_wav_16k(clip->audio).samples;
  const Generator generator = Generator::load(SH_DEMO_MODEL_DIR);
  int right = 0;
  for (int e = 0; e < motion::kNumEmotions; ++e) {
    GenerateOptions o;
    o.emotion = motion::emotion_name(e);
    o.speaker = clip->name.speaker;
    const auto decoded = motion::decode_frames(generate_clip(generator, samples, o).frames);
    motion::Clip m;
    m.poses = decoded.poses;
    m.trans = decoded.trans;
    m.betas = datasets::read_beat2_npz(clip->motion).betas;
    const int named = classifier.predict(body, m);
    right += named == e;
    std::printf("  %s asked %-9s named %s\n", clip->id.c_str(), o.emotion.c_str(), motion::emotion_name(named));
  }
  std::printf("%s in the 8 emotions: %d of 8 named as asked\n", clip->id.c_str(), right);
  EXPECT_GE(right, 6);
}

}  // namespace
}  // namespace sh::generate
