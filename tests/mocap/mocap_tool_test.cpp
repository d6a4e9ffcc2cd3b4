// socialhumanoid mocap, run as a user runs it, and its take through the tools downstream:
// the real walking2.c3d fitted into a BEAT2 take that data check, retarget and render take.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using sh::testing::run_tool;

TEST(MocapTool, InspectReportsWhatTheHeadersDeclare) {
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  SH_REQUIRE_SHARED(vicon, "mocap/markers_analogs.c3d");
  SH_REQUIRE_SHARED(cmu, "mocap/cmu_01_01.bvh");
  const auto r = run_tool("socialhumanoid-mocap", {"inspect", walking.string(), vicon.string(), cmu.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("44 markers, 1249 frames at 250 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("51 markers, 580 frames at 100 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("31 joints (+7 end sites), 96 channels, 2752 frames"), std::string::npos) << r.out;
}

TEST(MocapTool, FittedCaptureGoesThroughDataCheckRetargetAndRender) {
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  SH_REQUIRE_SHARED(speech, "beat2-sample/2_scott_0_2_2.wav");
  const fs::path dir = sh::testing::temp_dir("mocap_tool");
  const fs::path takes = dir / "takes", report = dir / "fit.json";
  sh::write_file_atomic(dir / "mocap.yaml", "fit:\n  weights:\n    velocity: 5\n");
  const std::vector<std::string> fit = {"fit", walking.string(), "--layout", "opensim-gait", "--out", takes.string(),
                                        "--config", (dir / "mocap.yaml").string(), "--set", "clean.cutoff_hz=8",
                                        "--emotion", "happiness", "--speaker-name", "walker", "--audio",
                                        speech.string(), "--audio-offset", "10", "--report", report.string()};
  auto r = run_tool("socialhumanoid-mocap", fit);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string id = "1_walker_0_65_65";  // happiness: BEAT2's sentences 65-72
  const fs::path npz = takes / "smplxflame_30" / (id + ".npz");
  ASSERT_TRUE(fs::exists(npz));
  ASSERT_TRUE(fs::exists(takes / "wave16k" / (id + ".wav")));
  EXPECT_EQ(sh::read_file(takes / "train_test_split.csv"), "id,type\n" + id + ",train\n");
  EXPECT_FALSE(fs::exists(takes / ".partial" / id));  // the resumable blocks go once the take is written
  const json rep = json::parse(sh::read_file(report));
  const json& take = rep["outputs"]["takes"][0];
  EXPECT_EQ(take["take"], id);
  EXPECT_EQ(take["per_marker"].size(), 44u);
  EXPECT_EQ(take["per_frame_rms_mm"].size(), 150u);  // 1249 frames at 250 Hz -> 30 fps
  EXPECT_LT(take["rms_mm"].get<double>(), 20.0);
  EXPECT_TRUE(take.contains("clean"));
  EXPECT_EQ(rep["config"]["fit"]["weights"]["velocity"], 5);        // from the file
  EXPECT_EQ(rep["config"]["clean"]["cutoff_hz"], 8);                // from --set
  EXPECT_EQ(rep["config"]["fit"]["weights"]["data"], 400.0);        // MoSh++'s default
  EXPECT_EQ(take["clean"]["cutoff_hz"], 8.0);                       // and used

  r = run_tool("socialhumanoid-data", {"check", takes.string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("happiness 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("problems (0): none"), std::string::npos) << r.out;

  // A second run skips the take (a batch resumes), --force fits it again.
  r = run_tool("socialhumanoid-mocap", fit);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("already written, skipped"), std::string::npos) << r.out;

  if (!fs::exists(std::string(std::getenv("SH_BIN_DIR")) + "/socialhumanoid-retarget")) {
    GTEST_SKIP() << "socialhumanoid-retarget is not built";
  }
  r = run_tool("socialhumanoid-retarget", {(takes / "smplxflame_30").string(), "--out", (dir / "g1").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  ASSERT_TRUE(fs::exists(dir / "g1" / (id + ".npz")));
  if (!fs::exists(std::string(std::getenv("SH_BIN_DIR")) + "/socialhumanoid-render")) {
    GTEST_SKIP() << "socialhumanoid-render is not built";
  }
  r = run_tool("socialhumanoid-render", {"--motion", npz.string(), "--robot", (dir / "g1" / (id + ".npz")).string(),
                                         "--out", (dir / "frame.png").string(), "--time", "2", "--width", "320",
                                         "--height", "180"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_GT(fs::file_size(dir / "frame.png"), 1000u);
}

TEST(MocapTool, TheViconUpperLimbCaptureFitsWithItsLayoutFile) {
  SH_REQUIRE_SHARED(vicon, "mocap/markers_analogs.c3d");
  const fs::path dir = sh::testing::temp_dir("mocap_tool_vicon");
  const fs::path layout = fs::path(SH_SOURCE_DIR) / "docs/layouts/pyomeca-upper-limb.yaml";
  const auto r = run_tool("socialhumanoid-mocap", {"fit", vicon.string(), "--layout", layout.string(), "--out",
                                                   (dir / "takes").string(), "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json take = json::parse(sh::read_file(dir / "r.json"))["outputs"]["takes"][0];
  EXPECT_EQ(take["per_marker"].size(), 43u);  // the subject's markers; the 8 box markers are not the body's
  ASSERT_EQ(take["ignored_labels"].size(), 8u);
  for (const auto& label : take["ignored_labels"]) EXPECT_EQ(label.get<std::string>().rfind("boite:", 0), 0u) << label;
  EXPECT_EQ(take["per_frame_rms_mm"].size(), 174u);  // 580 frames at 100 Hz -> 30 fps
  EXPECT_LT(take["rms_mm"].get<double>(), 20.0);
}

TEST(MocapTool, CleanWritesACleanedC3dAndImportTakesBvh) {
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  SH_REQUIRE_SHARED(cmu, "mocap/cmu_01_01.bvh");
  const fs::path dir = sh::testing::temp_dir("mocap_tool_clean");
  auto r = run_tool("socialhumanoid-mocap", {"clean", walking.string(), "--layout", "opensim-gait", "--out",
                                             (dir / "clean.c3d").string(), "--report", (dir / "r.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json clean = json::parse(sh::read_file(dir / "r.json"))["metrics"]["clean"];
  EXPECT_EQ(clean["markers"].size(), 44u);
  EXPECT_EQ(clean["frames"], 1249);
  r = run_tool("socialhumanoid-mocap", {"inspect", (dir / "clean.c3d").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("44 markers, 1249 frames at 250 Hz"), std::string::npos) << r.out;

  r = run_tool("socialhumanoid-mocap", {"import", cmu.string(), "--out", (dir / "imported").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("688 frames at 30 fps"), std::string::npos) << r.out;  // 2752 at 120 Hz
  EXPECT_TRUE(fs::exists(dir / "imported" / "smplxflame_30" / "cmu_01_01.npz"));
}

TEST(MocapTool, GloveFingersBecomeTheTakesHandPose) {
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  const fs::path dir = sh::testing::temp_dir("mocap_tool_gloves");
  // A 30 fps glove take whose left index curls by 1 degree a frame about Z.
  std::string bvh =
      "HIERARCHY\nROOT LeftHand\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
      " JOINT LeftHandIndex1\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n"
      "  End Site\n  {\n   OFFSET 1 0 0\n  }\n }\n}\nMOTION\nFrames: 150\nFrame Time: 0.0333333333\n";
  for (int t = 0; t < 150; ++t) bvh += "0 0 0 " + std::to_string(0.2 * t) + " 0 0\n";
  sh::write_file_atomic(dir / "gloves.bvh", bvh);
  const auto r = run_tool("socialhumanoid-mocap", {"fit", walking.string(), "--layout", "opensim-gait", "--gloves",
                                                   (dir / "gloves.bvh").string(), "--out", (dir / "takes").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(dir / "takes" / "smplxflame_30" / "1_actor_0_1_1.npz");
  ASSERT_EQ(clip.frames(), 150);
  // (Its frame time, 0.0333333333 s, puts its last frame a hair before the capture's: the last
  // capture frame holds the glove's last.)
  for (int t : {0, 50, 148}) EXPECT_NEAR(clip.poses(t, 3 * 25 + 2), 0.2 * t * M_PI / 180.0, 1e-4) << "frame " << t;
  EXPECT_NEAR(clip.poses(149, 3 * 25 + 2), 0.2 * 148 * M_PI / 180.0, 1e-4);
}

TEST(MocapTool, BadInputIsRefusedBeforeAnythingIsWritten) {
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  const fs::path dir = sh::testing::temp_dir("mocap_tool_bad");
  auto r = run_tool("socialhumanoid-mocap", {"fit", walking.string(), "--out", (dir / "a").string(), "--emotion", "glee"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("glee"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-mocap",
               {"fit", walking.string(), "--out", (dir / "b").string(), "--layout", (dir / "none.yaml").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("none.yaml"), std::string::npos) << r.err;
  // The Motive Baseline's labels are not walking2's: too few match, and the message says so.
  r = run_tool("socialhumanoid-mocap", {"fit", walking.string(), "--out", (dir / "c").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("labels are markers of this layout"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-mocap", {"fit", walking.string(), "--layout", "opensim-gait", "--out",
                                        (dir / "e").string(), "--set", "fit.weights.velocity=fast"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("fit.weights.velocity"), std::string::npos) << r.err;
  const fs::path truncated = dir / "cut.c3d";
  const std::string bytes = sh::read_file(walking);
  sh::write_file_atomic(truncated, bytes.substr(0, bytes.size() / 2));
  r = run_tool("socialhumanoid-mocap", {"fit", truncated.string(), "--layout", "opensim-gait", "--out", (dir / "d").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("cut.c3d"), std::string::npos) << r.err;
  for (const char* sub : {"a", "b", "c", "d", "e"}) EXPECT_FALSE(fs::exists(dir / sub)) << sub;
}

}  // namespace
