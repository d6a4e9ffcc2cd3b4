// socialhumanoid-retarget run as a user runs it: outputs, report, and bad input rejected with
// the file named and nothing written.
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../datasets/beat2_fixtures.h"
#include "real_clip.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using sh::testing::run_tool;

constexpr const char* kTool = "socialhumanoid-retarget";

TEST(RetargetTool, RetargetsTheRealClipAndReports) {
  SH_REQUIRE_SHARED(npz, sh::testing::retarget::kClip);
  const fs::path dir = sh::testing::temp_dir("retarget_tool_real");
  const fs::path out = dir / "out", rep = dir / "r.json";
  const auto r = run_tool(kTool, {npz.string(), "--robot", "g1", "--out", out.string(), "--report", rep.string(),
                                  "--chunk", "128"});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("2_scott_0_1_1: 1906 frames"), std::string::npos) << r.out;
  for (const char* f : {"2_scott_0_1_1.npz", "2_scott_0_1_1.csv", "joint_map.json", "retarget_config.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const auto npzf = sh::io::read_npz(out / "2_scott_0_1_1.npz");
  EXPECT_EQ(npzf.at("fps").to_scalar(), 50.0);
  EXPECT_EQ(npzf.at("dof_pos").shape, (std::vector<int64_t>{3226, 29}));
  EXPECT_EQ(npzf.at("dof_vel").shape, (std::vector<int64_t>{3226, 29}));
  EXPECT_EQ(npzf.at("root_pos").shape, (std::vector<int64_t>{3226, 3}));
  EXPECT_EQ(npzf.at("root_rot").shape, (std::vector<int64_t>{3226, 4}));
  const auto names = npzf.at("joint_names").to_strings();
  ASSERT_EQ(names.size(), 29u);
  EXPECT_EQ(names[0], "left_hip_pitch_joint");
  EXPECT_EQ(names[28], "right_wrist_yaw_joint");
  EXPECT_EQ(npzf.at("hardware_to_isaaclab").to_doubles()[1], 3.0);  // left hip roll is IsaacLab 3
  const json map = json::parse(sh::read_file(out / "joint_map.json"));
  EXPECT_EQ(map["isaaclab_order"][2], "waist_yaw_joint");
  EXPECT_EQ(map["isaaclab_to_hardware"][2], 12);
  const std::string csv = sh::read_file(out / "2_scott_0_1_1.csv");
  EXPECT_EQ(csv.rfind("frame,time_s,root_x", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3227);

  const json rep_j = json::parse(sh::read_file(rep));
  EXPECT_EQ(rep_j["job"], "retarget");
  ASSERT_EQ(rep_j["clips"].size(), 1u);
  const json& c = rep_j["clips"][0];
  EXPECT_EQ(c["input_frames"], 1906);
  EXPECT_LT(c["pos_error_mean_m"].get<double>(), 0.08);
  EXPECT_GE(c["joint_limit_margin_min_rad"].get<double>(), 0.0);
  EXPECT_GE(c["lowest_foot_height_m"].get<double>(), -1e-9);
  EXPECT_LE(c["max_velocity_ratio"].get<double>(), 1.0 + 1e-9);
  EXPECT_GT(c["frames_per_second"].get<double>(), 0.0);
  EXPECT_TRUE(c.contains("self_collision_frames"));
  EXPECT_EQ(c["bodies"].size(), 14u);
  EXPECT_TRUE(c["bodies"]["left_wrist_yaw_link"].contains("pos_error_max_m"));
  EXPECT_TRUE(c.contains("ik_solves_mean"));
  std::printf("tool: %.0f IK frames/s, %d frames with self-collision of %d\n", c["frames_per_second"].get<double>(),
              c["self_collision_frames"].get<int>(), c["output_frames"].get<int>());
}

// Each bad input: exit 1, the message names the file, the output folder stays empty.
void expect_rejected(const std::vector<std::string>& args, const std::string& needle, const fs::path& out) {
  const auto r = run_tool(kTool, args);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_TRUE(!fs::exists(out) || sh::testing::list_files(out).empty()) << needle;
}

TEST(RetargetTool, BadInputIsRejectedAndNothingWritten) {
  const fs::path dir = sh::testing::temp_dir("retarget_tool_bad");
  const fs::path out = dir / "out";
  const fs::path good = dir / "1_wayne_0_1_1.npz";
  sh::datasets::write_beat2_npz(good, sh::testing::beat2::make_clip("1_wayne_0_1_1", 12));
  // Missing file (and a good one before it: still nothing written).
  expect_rejected({good.string(), (dir / "nope.npz").string(), "--out", out.string()}, "nope.npz", out);
  // Wrong shapes.
  sh::motion::Clip c = sh::testing::beat2::make_clip("1_wayne_0_2_2", 12);
  const fs::path shapes = dir / "shapes.npz";
  sh::io::NpzMembers m;
  m["poses"] = sh::io::make_array(c.poses.leftCols(99), sh::io::DType::kF4);
  m["trans"] = sh::io::make_array(c.trans, sh::io::DType::kF8);
  m["betas"] = sh::io::make_vector(std::vector<double>(300, 0.0), sh::io::DType::kF4);
  m["mocap_frame_rate"] = sh::io::make_scalar(30, sh::io::DType::kI4);
  sh::io::write_npz(shapes, m);
  expect_rejected({good.string(), shapes.string(), "--out", out.string()}, "shapes.npz", out);
  // NaN frames.
  m["poses"] = sh::io::make_array(c.poses, sh::io::DType::kF4);
  sh::motion::RowMatrixXd t = c.trans;
  t(5, 1) = std::numeric_limits<double>::quiet_NaN();
  m["trans"] = sh::io::make_array(t, sh::io::DType::kF8);
  const fs::path nan = dir / "nan.npz";
  sh::io::write_npz(nan, m);
  expect_rejected({good.string(), nan.string(), "--out", out.string()}, "nan.npz", out);
  // Unknown robot.
  expect_rejected({good.string(), "--robot", "h1_with_wheels", "--out", out.string()}, "h1_with_wheels", out);
  // Not an npz; a folder without motion.
  const fs::path txt = dir / "notes.txt";
  sh::write_file_atomic(txt, "hello");
  expect_rejected({txt.string(), "--out", out.string()}, "notes.txt", out);
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  expect_rejected({empty.string(), "--out", out.string()}, "empty", out);
  // A bad config value.
  expect_rejected({good.string(), "--set", "ik.limit_gain=3", "--out", out.string()}, "ik.limit_gain", out);
  // Usage error.
  const auto r = run_tool(kTool, {good.string()});
  EXPECT_EQ(r.exit_code, 2);
  // And the good clip alone works (synthetic random poses: finite output).
  const auto ok = run_tool(kTool, {good.string(), "--out", out.string(), "--no-collision"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(out / "1_wayne_0_1_1.npz"));
}

}  // namespace
