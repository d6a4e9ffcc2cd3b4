// socialhumanoid-data, run as a user runs it: exit codes, messages, reports.
//
// Exit codes: 0 no problems; 1 problems found (the report is written and lists them) or the
// check could not run (nothing written); 2 usage errors.
#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../datasets/beat2_fixtures.h"
#include "sh/core/files.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
namespace fx = sh::testing::beat2;
using nlohmann::json;
using sh::testing::run_tool;

constexpr const char* kTool = "socialhumanoid-data";

json read_json(const fs::path& p) { return json::parse(sh::read_file(p)); }

TEST(DataTool, ChecksTheRealSample) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const fs::path out = sh::testing::temp_dir("data_tool_real") / "r.json";
  const auto r = run_tool(kTool, {"check", npz.parent_path().string(), "--report", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2_scott_0_1_1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1906"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("63.53"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("audio only"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problems (0): none"), std::string::npos) << r.out;

  ASSERT_TRUE(fs::exists(out));
  const json rep = read_json(out);
  EXPECT_EQ(rep["job"], "data");
  for (const char* key : {"inputs", "outputs", "timings_s", "metrics", "clips", "problems", "notes"}) {
    EXPECT_TRUE(rep.contains(key)) << key;
  }
  EXPECT_EQ(rep["inputs"]["dir"], npz.parent_path().string());
  EXPECT_GE(rep["timings_s"]["check"].get<double>(), 0.0);
  const json& m = rep["metrics"];
  EXPECT_EQ(m["motion_clips"], 1);
  EXPECT_EQ(m["motion_frames"], 1906);
  EXPECT_EQ(m["fps"], json::array({30.0}));
  EXPECT_NEAR(m["motion_seconds"].get<double>(), 63.53, 0.01);
  EXPECT_EQ(m["wavs"], 3);
  EXPECT_EQ(m["sample_rates"], json::array({16000}));
  EXPECT_EQ(m["problems"], 0);
  EXPECT_EQ(rep["problems"].size(), 0u);
  ASSERT_EQ(rep["clips"].size(), 3u);
  EXPECT_EQ(rep["clips"][0]["frames"], 1906);
  EXPECT_EQ(rep["clips"][0]["emotion"], "neutral");
  EXPECT_EQ(rep["clips"][1]["status"], "audio only");
}

TEST(DataTool, JsonOutputIsTheCheckResult) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const auto r = run_tool(kTool, {"check", npz.parent_path().string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["summary"]["motion_frames"], 1906);
  EXPECT_EQ(j["summary"]["wavs"], 3);
}

TEST(DataTool, MissingFolderFailsAndWritesNothing) {
  const fs::path dir = sh::testing::temp_dir("data_tool_missing");
  const fs::path out = dir / "r.json";
  const auto r = run_tool(kTool, {"check", (dir / "no_such_folder").string(), "--report", out.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("socialhumanoid-data: error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find((dir / "no_such_folder").string() + ": folder does not exist"), std::string::npos) << r.err;
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
}

TEST(DataTool, MalformedCsvFailsAndWritesNothing) {
  const fs::path dir = sh::testing::temp_dir("data_tool_csv");
  fx::write_pcm16_wav(dir / "data" / "2_scott_0_1_1.wav", 0.5);
  fx::write_bytes(dir / "data" / "train_test_split.csv", "id,type\n2_scott_0_1_1,holdout\n");
  const auto r = run_tool(kTool, {"check", (dir / "data").string(), "--report", (dir / "r.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("train_test_split.csv: line 2: type 'holdout'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "r.json"));
}

TEST(DataTool, UsageErrorsExitTwo) {
  EXPECT_EQ(run_tool(kTool, {}).exit_code, 2);
  EXPECT_EQ(run_tool(kTool, {"check"}).exit_code, 2);
  EXPECT_EQ(run_tool(kTool, {"check", "/tmp", "--bogus"}).exit_code, 2);
  EXPECT_EQ(run_tool(kTool, {"frobnicate"}).exit_code, 2);
  const auto help = run_tool(kTool, {"--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("check"), std::string::npos);
}

// Each bad file, in a folder of its own beside a good clip: exit 1, the message names the file
// and the problem, and the report is written and lists it.
struct BadCase {
  const char* name;
  std::function<bool(const fs::path& dir)> make;  // false: cannot be built here (skip)
  const char* file;
  const char* says;  // part of the problem text ("" = any)
};

void expect_problem_found(const BadCase& k) {
  const fs::path dir = sh::testing::temp_dir(std::string("data_tool_") + k.name);
  const fs::path data = dir / "data";
  sh::datasets::write_beat2_npz(data / "2_scott_0_9_9.npz", fx::make_clip("ok", 15));
  fx::write_pcm16_wav(data / "2_scott_0_9_9.wav", 0.5);
  if (!k.make(data)) GTEST_SKIP() << k.name << " cannot be built here";
  const fs::path out = dir / "r.json";
  const auto r = run_tool(kTool, {"check", data.string(), "--report", out.string()});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const std::string file = (data / k.file).string();
  // The table lists "<file>: <problem>" (the readers may add "[member]" after the file).
  EXPECT_NE(r.out.find(*k.says ? file + ": " + k.says : file), std::string::npos) << k.name << "\n" << r.out;
  EXPECT_NE(r.err.find("1 problem found"), std::string::npos) << r.err;
  ASSERT_TRUE(fs::exists(out)) << "the report is written when problems are found";
  const json rep = read_json(out);
  ASSERT_EQ(rep["problems"].size(), 1u) << rep["problems"].dump(2);
  EXPECT_NE(rep["problems"][0]["file"].get<std::string>().find(file), std::string::npos);
  EXPECT_NE(rep["problems"][0]["problem"].get<std::string>().find(k.says), std::string::npos);
  EXPECT_EQ(rep["metrics"]["problems"], 1);
  EXPECT_EQ(rep["metrics"]["motion_clips"].get<int>(), std::string(k.file).find(".npz") != std::string::npos ? 1 : 2);
}

bool with_wav(const fs::path& dir, const std::string& stem) {
  fx::write_pcm16_wav(dir / (stem + ".wav"), 0.4);
  return true;
}

TEST(DataTool, EmptyNpz) {
  expect_problem_found({"empty", [](const fs::path& d) { fx::write_empty_npz(d / "2_scott_0_1_1.npz"); return with_wav(d, "2_scott_0_1_1"); },
                        "2_scott_0_1_1.npz", ""});
}

TEST(DataTool, TruncatedNpz) {
  expect_problem_found({"truncated", [](const fs::path& d) { fx::write_truncated_npz(d / "2_scott_0_1_1.npz"); return with_wav(d, "2_scott_0_1_1"); },
                        "2_scott_0_1_1.npz", ""});
}

TEST(DataTool, NanPoses) {
  expect_problem_found({"nan", [](const fs::path& d) { fx::write_nan_npz(d / "2_scott_0_1_1.npz", 3); return with_wav(d, "2_scott_0_1_1"); },
                        "2_scott_0_1_1.npz", "'poses' has NaN at frame 3"});
}

TEST(DataTool, WrongShapePoses) {
  expect_problem_found({"shape", [](const fs::path& d) { fx::write_wrong_shape_npz(d / "2_scott_0_1_1.npz"); return with_wav(d, "2_scott_0_1_1"); },
                        "2_scott_0_1_1.npz", "array 'poses' has shape (10, 163), expected (T, 165)"});
}

TEST(DataTool, Mp3AsWav) {
  expect_problem_found({"mp3",
                        [](const fs::path& d) {
                          sh::datasets::write_beat2_npz(d / "2_scott_0_103_103.npz", fx::make_clip("m", 15));
                          return fx::write_mp3_as_wav(d / "2_scott_0_103_103.wav");
                        },
                        "2_scott_0_103_103.wav", ""});
}

}  // namespace
