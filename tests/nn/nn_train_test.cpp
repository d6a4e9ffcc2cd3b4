// Training machinery (torch-free interface): resume after a crash equals an uninterrupted run,
// a mismatched config is refused, a short run learns; the tokenizer's frame bookkeeping; and
// the train-rvq / rvq tools run as a user runs them.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "nn_fixtures.h"
#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/clips.h"
#include "sh/io/npy.h"
#include "sh/motion/frame333.h"
#include "sh/nn/run_state.h"
#include "sh/nn/rvq_config.h"
#include "sh/nn/tokenizer.h"
#include "sh/nn/train.h"
#include "sh/testing/testing.h"

namespace sh::nn {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

json tiny_config(int64_t max_steps, int64_t checkpoint_every) {
  return resolve_rvq_config("", {"train.max_steps=" + std::to_string(max_steps),
                                 "train.checkpoint_every=" + std::to_string(checkpoint_every), "train.seed=11",
                                 "train.workers=2", "train.threads=2"},
                            "tiny");
}

struct Crash : std::runtime_error {
  Crash() : std::runtime_error("simulated crash") {}
};

std::vector<std::string> csv_lines(const fs::path& p) {
  std::istringstream in(read_file(p));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// step, lr, loss and the per-part columns (not the timing columns at the end).
std::string without_timing(const std::string& row) {
  std::string r = row;
  for (int i = 0; i < 2; ++i) r = r.substr(0, r.rfind(','));
  return r;
}

// A run resumed by a build that logs another column: the kept rows are rewritten under the new
// header (a missing column as nan), the rows past the resume step dropped.
TEST(ScalarLog, ResumeRewritesTheKeptRowsInTheNewColumns) {
  const fs::path p = sh::testing::temp_dir("scalar_log") / "scalars.csv";
  write_file_atomic(p, "step,loss,mse_u\n10,1.5,0.5\n20,1.25,0.25\n30,1,0.2\n");
  {
    ScalarLog log(p, {"step", "loss", "mse_delta", "mse_u"}, 20);
    log.append({{"step", 30}, {"loss", 0.5}, {"mse_delta", 0.125}, {"mse_u", 0.1}});
  }
  EXPECT_EQ(read_file(p), "step,loss,mse_delta,mse_u\n10,1.5,nan,0.5\n20,1.25,nan,0.25\n30,0.5,0.125,0.1\n");
  {
    ScalarLog same(p, {"step", "loss", "mse_delta", "mse_u"}, 10);  // same columns: rows kept as written
  }
  EXPECT_EQ(read_file(p), "step,loss,mse_delta,mse_u\n10,1.5,nan,0.5\n");
}

TEST(TrainRvq, ResumedAfterACrashItsLossesEqualAnUninterruptedRun) {
  const fs::path data = sh::testing::nn::wave_folder("train_resume_data");
  const fs::path root = sh::testing::temp_dir("train_resume");
  TrainRvqOptions a;
  a.data = data;
  a.out = root / "a";
  a.config = tiny_config(9, 3);
  a.show_progress = false;
  const TrainRvqResult full = train_rvq(a);
  ASSERT_EQ(full.steps.size(), 9u);
  EXPECT_FALSE(full.resumed);

  TrainRvqOptions b = a;
  b.out = root / "b";
  b.on_step = [](int64_t step, const std::map<std::string, double>&) {
    if (step == 5) throw Crash();  // after the checkpoint at 3 and two more logged rows
  };
  EXPECT_THROW(train_rvq(b), Crash);
  b.on_step = nullptr;
  const TrainRvqResult resumed = train_rvq(b);
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.start_step, 3);
  EXPECT_EQ(resumed.end_step, 9);
  ASSERT_EQ(resumed.steps.size(), 6u);
  for (size_t i = 0; i < resumed.steps.size(); ++i) {
    const auto& r = resumed.steps[i];
    const auto& f = full.steps[i + 3];
    EXPECT_EQ(r.at("step"), f.at("step"));
    for (const auto& [key, value] : f) {
      if (key == "windows_per_s" || key == "elapsed_s") continue;
      EXPECT_EQ(r.at(key), value) << key << " at step " << f.at("step");
    }
  }
  // The CSV of the crashed-and-resumed run has each step once, with the uninterrupted values.
  const auto la = csv_lines(a.out / "scalars.csv"), lb = csv_lines(b.out / "scalars.csv");
  ASSERT_EQ(la.size(), 10u);
  ASSERT_EQ(lb.size(), la.size());
  for (size_t i = 0; i < la.size(); ++i) EXPECT_EQ(without_timing(lb[i]), without_timing(la[i]));
  // Resolved config and statistics are in the run folder.
  EXPECT_TRUE(fs::exists(b.out / "config.json"));
  EXPECT_TRUE(fs::exists(b.out / "stats.npz"));
  EXPECT_TRUE(fs::exists(b.out / "report.json"));

  // Another model size on the same run folder is refused, naming the checkpoint.
  TrainRvqOptions c = a;
  c.out = b.out;
  c.config = resolve_rvq_config("", {"train.max_steps=12", "model.width=16", "train.seed=11"}, "tiny");
  try {
    train_rvq(c);
    FAIL() << "expected a config mismatch error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), (b.out / "checkpoint.pt").string());
    EXPECT_NE(e.problem().find("model.width"), std::string::npos) << e.problem();
  }
}

TEST(TrainRvq, ShortRunBeatsTheMeanPoseAndTokensKeepTheFrameCount) {
  const fs::path data = sh::testing::nn::wave_folder("train_learn_data");
  TrainRvqOptions o;
  o.data = data;
  o.out = sh::testing::temp_dir("train_learn") / "run";
  o.config = resolve_rvq_config("", {"train.max_steps=120", "train.checkpoint_every=1000", "train.seed=3"}, "tiny");
  o.show_progress = false;
  const TrainRvqResult r = train_rvq(o);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i) {
    first += r.steps[i].at("loss");
    last += r.steps[r.steps.size() - 1 - i].at("loss");
  }
  EXPECT_LT(last, 0.8 * first);

  const RvqTokenizer tok = RvqTokenizer::load(o.out / "checkpoint.pt");
  EXPECT_EQ(tok.step(), 120);
  datasets::ClipSetOptions co;
  co.splits = {"test"};
  const datasets::ClipSet test = datasets::load_clip_set(data, co);
  const json e = evaluate_reconstruction(tok, test, body::standin_body());
  const double model_mm = e["model"]["all"]["joint_mm"], base_mm = e["mean_pose"]["all"]["joint_mm"];
  EXPECT_LT(model_mm, base_mm) << e.dump(1);
  EXPECT_EQ(e["codebooks"]["upper"].size(), 6u);

  // 37 frames: 10 tokens (padded to 40), decoded back to 37.
  const motion::RowMatrixXd frames = test.clips[0].frames.topRows(37).cast<double>();
  const Encoded enc = tok.encode(frames);
  ASSERT_EQ(enc.parts.size(), 3u);
  EXPECT_EQ(enc.parts[0].codes.rows(), 10);
  EXPECT_EQ(enc.parts[0].codes.cols(), 6);
  EXPECT_EQ(enc.parts[0].latent.cols(), tok.config().model.code_dim);
  const motion::RowMatrixXd from_codes = tok.decode(enc, false, &frames);
  const motion::RowMatrixXd from_latents = tok.decode(enc, true, &frames);
  EXPECT_EQ(from_codes.rows(), 37);
  EXPECT_LT((from_codes - from_latents).cwiseAbs().maxCoeff(), 1e-3);
  // Jaw (joint 22) comes from the base unchanged.
  EXPECT_EQ(from_codes.block(0, 6 * 22, 37, 6), frames.block(0, 6 * 22, 37, 6));

  // The latents decoded as a stream, in chunks of any size (none too), equal one decode of
  // the whole sequence, and the stream holds frames back until their receptive field is in.
  const motion::RowMatrixXd clip = test.clips[0].frames.cast<double>();
  const Encoded all = tok.encode(clip);
  const motion::RowMatrixXd once = tok.decode(all, true);
  const int64_t n = all.parts[0].latent.rows(), D = tok.config().model.code_dim;
  ASSERT_GT(n, 21);  // more than the chunks below
  motion::RowMatrixXf side(n, 3 * D);
  for (int p = 0; p < 3; ++p) side.middleCols(p * D, D) = all.parts[static_cast<size_t>(p)].latent;
  LatentDecoder stream(tok);
  motion::RowMatrixXd streamed(0, motion::kFrameDims);
  const auto append = [&](const motion::RowMatrixXd& f) {
    streamed.conservativeResize(streamed.rows() + f.rows(), Eigen::NoChange);
    streamed.bottomRows(f.rows()) = f;
  };
  int64_t at = 0, held_back = 0;
  for (int64_t size : {1, 5, 0, 12, 3}) {
    append(stream.push(side.middleRows(at, size)));
    at += size;
    held_back = std::max(held_back, 4 * at - streamed.rows());
  }
  append(stream.push(side.bottomRows(n - at)));
  append(stream.finish());
  ASSERT_EQ(streamed.rows(), 4 * n);
  EXPECT_GT(held_back, 4) << "frames near the newest token wait for the tokens after it";
  EXPECT_LT((streamed.topRows(once.rows()) - once).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Tools, TrainResumeEncodeDecodeEval) {
  const fs::path data = sh::testing::nn::wave_folder("tools_data");
  const fs::path dir = sh::testing::temp_dir("tools_rvq");
  const fs::path run = dir / "run";
  // OpenMP threads that spin while waiting are ~10x slower on a loaded machine (measured: tiny
  // profile, 2 threads, 5 other jobs on 2 cores); the tools inherit this.
  setenv("OMP_WAIT_POLICY", "PASSIVE", 0);
  const std::vector<std::string> train = {"--data", data.string(), "--out", run.string(), "--profile", "tiny",
                                          "--max-steps", "4", "--threads", "2", "--quiet"};
  auto r = sh::testing::run_tool("socialhumanoid-train-rvq", train);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The same command with more steps resumes from the run's own config.json.
  r = sh::testing::run_tool("socialhumanoid-train-rvq",
                            {"--data", data.string(), "--out", run.string(), "--max-steps", "6", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("steps 4 -> 6 (resumed)"), std::string::npos) << r.out;
  EXPECT_EQ(csv_lines(run / "scalars.csv").size(), 7u);

  const fs::path clip = data / "smplxflame_30" / "2_scott_0_24_24.npz";
  const fs::path ckpt = run / "checkpoint.pt";
  r = sh::testing::run_tool("socialhumanoid-rvq", {"encode", "--ckpt", ckpt.string(), "--motion", clip.string(),
                                                   "--out", (dir / "tokens.npz").string(), "--report",
                                                   (dir / "encode.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const io::NpzFile tokens = io::read_npz(dir / "tokens.npz");
  EXPECT_EQ(tokens.at("upper_codes").shape, (std::vector<int64_t>{24, 6}));
  EXPECT_EQ(tokens.at("hands_latent").shape, (std::vector<int64_t>{24, 16}));
  const json report = json::parse(read_file(dir / "encode.json"));
  EXPECT_GT(report["metrics"]["reconstruction"]["hands"]["joint_mm"].get<double>(), 0.0);
  EXPECT_GT(report["metrics"]["codebooks"]["lower"][0]["perplexity"].get<double>(), 1.0);

  r = sh::testing::run_tool("socialhumanoid-rvq", {"decode", "--ckpt", ckpt.string(), "--tokens",
                                                   (dir / "tokens.npz").string(), "--out", (dir / "back.npz").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const motion::Clip back = datasets::read_beat2_npz(dir / "back.npz");
  EXPECT_EQ(back.frames(), 96);

  r = sh::testing::run_tool("socialhumanoid-rvq", {"eval", "--ckpt", ckpt.string(), "--data", data.string(),
                                                   "--split", "test", "--report", (dir / "eval.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json::parse(read_file(dir / "eval.json"))["metrics"].contains("mean_pose"));

  // A truncated checkpoint: exit 1, the message names the file, nothing written.
  const std::string bytes = read_file(ckpt);
  write_file_atomic(dir / "cut.pt", bytes.substr(0, bytes.size() - 100));
  r = sh::testing::run_tool("socialhumanoid-rvq", {"encode", "--ckpt", (dir / "cut.pt").string(), "--motion",
                                                   clip.string(), "--out", (dir / "never.npz").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((dir / "cut.pt").string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "never.npz"));
}

}  // namespace
}  // namespace sh::nn
