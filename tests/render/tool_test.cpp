// socialhumanoid-render run as a user runs it: video with audio, PNG frame, grid, exports,
// plots, and bad input rejected with the file named and nothing written.
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"
#include "sh/io/wav.h"
#include "sh/retarget/output.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using sh::testing::run_tool;

constexpr const char* kTool = "socialhumanoid-render";

bool have(const char* program) { return std::system((std::string("command -v ") + program + " > /dev/null 2>&1").c_str()) == 0; }

struct Inputs {
  fs::path dir, motion, motion2, robot, wav;
};

Inputs make_inputs(const std::string& name) {
  Inputs in;
  in.dir = sh::testing::temp_dir(name);
  in.motion = in.dir / "1_test_0_1_1.npz";
  in.motion2 = in.dir / "1_test_0_2_2.npz";
  in.robot = in.dir / "g1.npz";
  in.wav = in.dir / "speech.wav";
  sh::datasets::write_beat2_npz(in.motion, sh::testing::render::standing_clip(24));
  sh::datasets::write_beat2_npz(in.motion2, sh::testing::render::standing_clip(15, 30.0, "1_test_0_2_2"));
  const auto& model = sh::robot::g1_model();
  sh::retarget::write_motion_npz(in.robot, sh::testing::render::standing_robot(model, 40), model);
  sh::io::Audio a;
  a.samples.assign(16000, 0.0f);
  for (size_t i = 0; i < a.samples.size(); ++i) a.samples[i] = 0.2f * std::sin(0.1f * i);
  sh::io::write_wav(in.wav, a);
  return in;
}

TEST(RenderTool, VideoWithAudioAndReport) {
  if (!have("ffmpeg")) GTEST_SKIP() << "needs ffmpeg";
  const Inputs in = make_inputs("render_tool_video");
  const fs::path out = in.dir / "out", mp4 = out / "v.mp4", rep = out / "r.json";
  fs::create_directories(out);
  const auto r = run_tool(kTool, {"--motion", in.motion.string(), "--robot", in.robot.string(), "--audio",
                                  in.wav.string(), "--out", mp4.string(), "--width", "256", "--height", "144",
                                  "--report", rep.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("frames/s"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(mp4));
  const json j = json::parse(sh::read_file(rep));
  EXPECT_EQ(j["metrics"]["frames"], 24);
  EXPECT_TRUE(j["metrics"]["audio"].get<bool>());
  EXPECT_GT(j["metrics"]["frames_per_s"].get<double>(), 0);
  EXPECT_EQ(j["config"]["robot_geometry"], "collision geometry");
  EXPECT_EQ(sh::testing::list_files(out).size(), 2u) << "the video and the report, nothing else";
}

TEST(RenderTool, PngFrameAndGridWithLabels) {
  const Inputs in = make_inputs("render_tool_png");
  const fs::path png = in.dir / "f.png";
  auto r = run_tool(kTool, {"--motion", in.motion.string(), "--robot", in.robot.string(), "--out", png.string(),
                            "--time", "0.5", "--width", "320", "--height", "180", "--view", "three-quarter"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(sh::read_file(png).substr(1, 3), "PNG");
  EXPECT_NE(r.out.find("frame 16 of 24"), std::string::npos) << r.out;
  r = run_tool(kTool, {"--motion", in.motion.string(), "--motion", in.motion2.string(), "--label", "GT", "--label",
                       "ours", "--style", "skeleton", "--out", (in.dir / "grid.png").string(), "--width", "320",
                       "--height", "120"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(fs::exists(in.dir / "grid.png"));
  r = run_tool(kTool, {"--motion", in.motion.string(), "--motion", in.motion2.string(), "--grid", "2x1", "--style",
                       "skeleton", "--out", (in.dir / "grid21.png").string(), "--width", "320", "--height", "120"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  r = run_tool(kTool, {"--motion", in.motion.string(), "--motion", in.motion2.string(), "--grid", "1x1", "--out",
                       (in.dir / "bad.png").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--grid: 1x1 holds 1 cells, not the 2 given"), std::string::npos) << r.err;
  r = run_tool(kTool, {"--motion", in.motion.string(), "--grid", "four", "--out", (in.dir / "bad.png").string()});
  EXPECT_NE(r.err.find("'four' is not COLSxROWS"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(in.dir / "bad.png"));
}

TEST(RenderTool, ExportsBvhGlbAndCsv) {
  const Inputs in = make_inputs("render_tool_export");
  const auto r = run_tool(kTool, {"export", "--motion", in.motion.string(), "--bvh", (in.dir / "a.bvh").string(),
                                  "--glb", (in.dir / "a.glb").string(), "--robot", in.robot.string(), "--csv",
                                  (in.dir / "g1.csv").string(), "--bvh-scale", "100"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(sh::read_file(in.dir / "a.bvh").find("Frames: 24"), std::string::npos);
  EXPECT_EQ(sh::read_file(in.dir / "a.glb").substr(0, 4), "glTF");
  EXPECT_EQ(sh::read_file(in.dir / "g1.csv").rfind("frame,time_s", 0), 0u);
}

TEST(RenderTool, PlotSubcommand) {
  if (!have("gnuplot")) GTEST_SKIP() << "needs gnuplot";
  const fs::path dir = sh::testing::temp_dir("render_tool_plot");
  sh::write_file_atomic(dir / "sweep.csv", "cfg,fgd\n1,2\n2,1\n3,1.5\n");
  const auto r = run_tool(kTool, {"plot", "--csv", (dir / "sweep.csv").string(), "--x", "cfg", "--y", "fgd", "--out",
                                  (dir / "fgd.svg").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(sh::read_file(dir / "fgd.svg").find("<svg"), std::string::npos);
}

TEST(RenderTool, BadInputNamesTheFileAndWritesNothing) {
  const Inputs in = make_inputs("render_tool_bad");
  const fs::path out = in.dir / "out";
  fs::create_directories(out);
  const std::string mp4 = (out / "v.mp4").string();
  auto r = run_tool(kTool, {"--motion", (in.dir / "nope.npz").string(), "--out", mp4});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nope.npz"), std::string::npos) << r.err;
  // A robot npz given as the human motion: no 'poses'.
  r = run_tool(kTool, {"--motion", in.robot.string(), "--out", mp4});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("g1.npz"), std::string::npos) << r.err;
  // A human npz given as the robot motion.
  r = run_tool(kTool, {"--motion", in.motion.string(), "--robot", in.motion.string(), "--out", mp4});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1_test_0_1_1.npz"), std::string::npos) << r.err;
  // Audio that is not a WAV.
  r = run_tool(kTool, {"--motion", in.motion.string(), "--audio", in.motion.string(), "--out", mp4});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1_test_0_1_1.npz"), std::string::npos) << r.err;
  r = run_tool(kTool, {"--motion", in.motion.string(), "--out", (out / "v.avi").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("v.avi"), std::string::npos) << r.err;
  r = run_tool(kTool, {"--motion", in.motion.string(), "--robot", in.robot.string(), "--robot", in.robot.string(),
                       "--out", mp4});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("one --robot per --motion"), std::string::npos) << r.err;
  r = run_tool(kTool, {"--bogus"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(sh::testing::list_files(out).empty());
}

}  // namespace
