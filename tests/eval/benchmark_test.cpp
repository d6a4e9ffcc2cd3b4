// The Table II protocol over folders, in-process and through `socialhumanoid eval`: ground truth
// scores as itself, a still body has no diversity and other beats, missing predictions and bad
// folders are clear errors with nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/benchmark.h"
#include "sh/testing/testing.h"

namespace fs = std::filesystem;

namespace {

// ground truth: the real clip as the test split; predictions: a copy and a still (mean-pose) body.
struct Folders {
  fs::path data, copy, still;
};

Folders make_folders(const fs::path& npz, const fs::path& wav, const std::string& name) {
  Folders f;
  const fs::path root = sh::testing::temp_dir(name);
  f.data = root / "data";
  fs::create_directories(f.data / "smplxflame_30");
  fs::create_directories(f.data / "wave16k");
  fs::copy_file(npz, f.data / "smplxflame_30" / npz.filename());
  fs::copy_file(wav, f.data / "wave16k" / wav.filename());
  std::ofstream(f.data / "train_test_split.csv") << "id,type\n2_scott_0_1_1,test\n";
  f.copy = root / "copy";
  f.still = root / "still";
  fs::create_directories(f.copy);
  fs::create_directories(f.still);
  fs::copy_file(npz, f.copy / npz.filename());
  sh::motion::Clip c = sh::datasets::read_beat2_npz(npz);
  const Eigen::RowVectorXd mean = c.poses.colwise().mean();
  for (int t = 0; t < c.frames(); ++t) c.poses.row(t) = mean;
  sh::datasets::write_beat2_npz(f.still / npz.filename(), c);
  std::ofstream(f.still / "meta.json") << R"({"name": "Mean pose", "nfe": 1})";
  return f;
}

}  // namespace

TEST(EvalBenchmark, GroundTruthCopyAndStillBody) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  SH_REQUIRE_SHARED(wav, "beat2-sample/2_scott_0_1_1.wav");
  const Folders f = make_folders(npz, wav, "eval_benchmark");
  const auto truth = sh::eval::split_clips(sh::datasets::scan_beat2(f.data), "test");
  ASSERT_EQ(truth.size(), 1u);
  const auto& body = sh::body::standin_body();
  const sh::eval::BenchmarkOptions o;
  const sh::eval::MethodRow gt = sh::eval::evaluate_ground_truth(truth, body, o, nullptr);
  const sh::eval::MethodRow copy = sh::eval::evaluate_predictions(f.copy, truth, body, o, nullptr);
  const sh::eval::MethodRow still = sh::eval::evaluate_predictions(f.still, truth, body, o, nullptr);
  EXPECT_DOUBLE_EQ(copy.bc, gt.bc);
  EXPECT_DOUBLE_EQ(copy.l1div, gt.l1div);
  EXPECT_GT(gt.l1div, 1.0);
  EXPECT_LT(still.l1div, 1e-9);
  EXPECT_EQ(still.bc, 0.0);  // a body that never moves has no speed minima above the threshold
  // Motion energy: the still body's wrists do not move; the real clip's do.
  EXPECT_EQ(still.wrist_speed, 0.0);
  EXPECT_GT(gt.wrist_speed, 0.05);
  EXPECT_DOUBLE_EQ(copy.wrist_speed, gt.wrist_speed);
  // AIST only from per-clip generate reports beside the motion.
  EXPECT_LT(copy.aist_s, 0.0);
  std::ofstream(f.copy / "2_scott_0_1_1.json")
      << R"({"timings_s": {"generate": 0.25}, "config": {"threads": 2}, "metrics": {"model": {"parameters": 7}}})";
  const sh::eval::MethodRow timed = sh::eval::evaluate_predictions(f.copy, truth, body, o, nullptr);
  EXPECT_DOUBLE_EQ(timed.aist_s, 0.25);
  EXPECT_EQ(timed.aist_context["threads"], 2);
  EXPECT_EQ(timed.aist_context["parameters"], 7);
  fs::remove(f.copy / "2_scott_0_1_1.json");
  EXPECT_EQ(still.name, "Mean pose");
  EXPECT_EQ(still.nfe, "1");
  const std::string md = sh::eval::format_table({gt, copy, still}, "markdown");
  EXPECT_NE(md.find("| Ground Truth"), std::string::npos);
  EXPECT_NE(md.find("Mean pose"), std::string::npos);
  const std::string csv = sh::eval::format_table({gt}, "csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "Method,FGD x10^-1,BC,BC other speech,Diversity,Emotion match,Wrist m/s,NFE,AIST s,Clips");
  EXPECT_LT(gt.bc_mismatched, 0.0);  // one clip: no other speech to score against
  EXPECT_THROW(sh::eval::format_table({gt}, "html"), std::invalid_argument);
}

// The control: each clip's motion against the next clip's speech. Two clips with the same motion
// and different speech make the pairing checkable: clip A's mismatched score is the motion
// against B's speech, which is clip B's own score, and the other way round.
TEST(EvalBenchmark, BcAgainstMismatchedSpeechScoresEachClipWithTheNextClipsSpeech) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  SH_REQUIRE_SHARED(wav, "beat2-sample/2_scott_0_1_1.wav");
  SH_REQUIRE_SHARED(wav2, "beat2-sample/2_scott_0_2_2.wav");
  const Folders f = make_folders(npz, wav, "eval_mismatched");
  fs::copy_file(npz, f.data / "smplxflame_30" / "2_scott_0_2_2.npz");
  fs::copy_file(wav2, f.data / "wave16k" / "2_scott_0_2_2.wav");
  std::ofstream(f.data / "train_test_split.csv") << "id,type\n2_scott_0_1_1,test\n2_scott_0_2_2,test\n";
  const auto truth = sh::eval::split_clips(sh::datasets::scan_beat2(f.data), "test");
  ASSERT_EQ(truth.size(), 2u);
  const sh::eval::MethodRow gt =
      sh::eval::evaluate_ground_truth(truth, sh::body::standin_body(), sh::eval::BenchmarkOptions{}, nullptr);
  const auto& a = gt.per_clip[0];
  const auto& b = gt.per_clip[1];
  EXPECT_EQ(a["id"], "2_scott_0_1_1");
  EXPECT_EQ(a["mismatched_speech"], "2_scott_0_2_2");
  EXPECT_EQ(b["mismatched_speech"], "2_scott_0_1_1");
  EXPECT_DOUBLE_EQ(a["bc_mismatched"].get<double>(), b["bc"].get<double>());
  EXPECT_DOUBLE_EQ(b["bc_mismatched"].get<double>(), a["bc"].get<double>());
  EXPECT_NE(a["bc"].get<double>(), b["bc"].get<double>());  // the two speeches do differ
  EXPECT_GE(gt.bc_mismatched, 0.0);
  std::printf("real clip: BC %.4f against its own speech, %.4f against 2_scott_0_2_2's\n", a["bc"].get<double>(),
              a["bc_mismatched"].get<double>());
}

TEST(EvalBenchmark, ToolPrintsTheTableAndFailsCleanly) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  SH_REQUIRE_SHARED(wav, "beat2-sample/2_scott_0_1_1.wav");
  const Folders f = make_folders(npz, wav, "eval_tool");
  const fs::path report = f.data.parent_path() / "r.json";
  auto r = sh::testing::run_tool("socialhumanoid-eval", {"--data", f.data.string(), "--pred", f.still.string(),
                                                           "--no-emotion", "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Ground Truth"), std::string::npos);
  EXPECT_NE(r.out.find("Mean pose"), std::string::npos);
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["metrics"]["methods"].size(), 2u);
  EXPECT_GT(j["metrics"]["methods"][0]["bc"].get<double>(), 0.3);

  // A prediction folder that lacks the clip: error naming it, nothing written.
  const fs::path empty = f.data.parent_path() / "empty";
  fs::create_directories(empty);
  const fs::path report2 = f.data.parent_path() / "r2.json";
  r = sh::testing::run_tool("socialhumanoid-eval", {"--data", f.data.string(), "--pred", empty.string(), "--no-emotion",
                                                    "--report", report2.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no prediction for 1 of 1 clips (2_scott_0_1_1)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(report2));
  // A split with no clips, a folder that does not exist, and the emotion classifier without a
  // train split.
  r = sh::testing::run_tool("socialhumanoid-eval", {"--data", f.data.string(), "--split", "val", "--no-emotion"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no clips of split 'val'"), std::string::npos) << r.err;
  r = sh::testing::run_tool("socialhumanoid-eval", {"--data", "/nonexistent/corpus"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/corpus"), std::string::npos) << r.err;
  r = sh::testing::run_tool("socialhumanoid-eval", {"--data", f.data.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no labelled clips of split 'train'"), std::string::npos) << r.err;
}

// --fgd through the tool: features taken while the metrics read each clip (one read per file);
// a copy of the ground truth scores 0, a still body more.
TEST(EvalBenchmark, ToolScoresFgdWithATrainedExtractor) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  SH_REQUIRE_SHARED(wav, "beat2-sample/2_scott_0_1_1.wav");
  const Folders f = make_folders(npz, wav, "eval_fgd");
  const fs::path run = f.data.parent_path() / "fgd";
  auto r = sh::testing::run_tool("socialhumanoid-train-fgd", {"--data", f.data.string(), "--out", run.string(),
                                                                "--splits", "test", "--max-steps", "6",
                                                                "--check-splits", "none"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path report = f.data.parent_path() / "r.json";
  r = sh::testing::run_tool("socialhumanoid-eval", {"--data", f.data.string(), "--pred", f.copy.string(), "--pred",
                                                    f.still.string(), "--no-emotion", "--fgd", run.string(),
                                                    "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& m = j["metrics"]["methods"];
  ASSERT_EQ(m.size(), 3u);
  EXPECT_TRUE(m[0]["fgd"].is_null()) << "the ground truth row has no FGD";
  EXPECT_NEAR(m[1]["fgd"].get<double>(), 0.0, 1e-9);
  EXPECT_GT(m[2]["fgd"].get<double>(), 1e-6);
  EXPECT_EQ(j["metrics"]["fgd_extractor_step"], 6);
}

