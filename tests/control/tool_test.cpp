// socialhumanoid-sim as a user runs it: exit codes, messages, the report, nothing written on
// bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sh/control/g1_gains.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"
#include "sh/robot/g1.h"
#include "sh/testing/testing.h"
#include "test_refs.h"

namespace sh::control {
namespace {

using sh::testing::run_tool;

std::filesystem::path refs_file(const std::string& name, double seconds) {
  const auto dir = sh::testing::temp_dir(name);
  const robot::RobotModel& model = robot::g1_model();
  testing::write_reference(dir / "refs.npz", testing::arm_motion(g1_gains(model), seconds), model);
  return dir / "refs.npz";
}

TEST(SimTool, RunsAndReports) {
  const auto refs = refs_file("simtool_ok", 3.0);
  const auto report = refs.parent_path() / "r.json";
  const auto r = run_tool("socialhumanoid-sim", {"--refs", refs.string(), "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("real-time factor"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tracking RMS"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(sh::read_file(report));
  EXPECT_EQ(j["job"], "sim");
  const nlohmann::json& m = j["metrics"];
  EXPECT_LT(m["tracking_error_rad"]["arms"]["rms"].get<double>(), 0.1);
  EXPECT_TRUE(m["tracking_error_rad"].contains("waist"));
  EXPECT_TRUE(m["tracking_error_rad"].contains("legs"));
  EXPECT_EQ(m["falls"], 0);
  EXPECT_EQ(m["damping_time_s"].get<double>(), 0.0);
  EXPECT_EQ(m["commands_outside_limits"], 0);
  EXPECT_GT(m["real_time_factor"].get<double>(), 0.0);
  EXPECT_TRUE(m.contains("root_drift_m"));
  EXPECT_EQ(m["joint_rms_rad"].size(), 29u);
  EXPECT_DOUBLE_EQ(j["config"]["pd_rate_hz"].get<double>(), 500.0);
}

TEST(SimTool, BadInputsAreClearAndWriteNothing) {
  const auto dir = sh::testing::temp_dir("simtool_bad");
  const auto report = dir / "r.json";
  auto r = run_tool("socialhumanoid-sim", {});
  EXPECT_EQ(r.exit_code, 2);
  r = run_tool("socialhumanoid-sim", {"--refs", (dir / "missing.npz").string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.npz"), std::string::npos) << r.err;
  const auto refs = refs_file("simtool_bad_refs", 1.0);
  r = run_tool("socialhumanoid-sim", {"--refs", refs.string(), "--controller", "magic", "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--controller"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-sim",
               {"--refs", refs.string(), "--controller", "onnx:" + (dir / "none.onnx").string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none.onnx"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-sim", {"--refs", refs.string(), "--video", (dir / "v.avi").string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("v.avi"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-sim", {"--refs", (dir / "missing.npz").string(), "--video", (dir / "v.mp4").string()});
  EXPECT_EQ(r.exit_code, 1);
  io::NpzMembers z;
  z["fps"] = io::make_scalar(50, io::DType::kF8);
  z["dof_pos"] = io::make_array(motion::RowMatrixXd::Zero(20, 23), io::DType::kF8);
  io::write_npz(dir / "g1_23dof.npz", z);
  r = run_tool("socialhumanoid-sim", {"--refs", (dir / "g1_23dof.npz").string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("g1_23dof.npz"), std::string::npos) << r.err;
  r = run_tool("socialhumanoid-sim", {"--refs", refs.string(), "--report", (dir / "no_such_dir" / "r.json").string()});
  EXPECT_EQ(r.exit_code, 1);
  // Nothing was written by any of the failed runs.
  for (const auto& f : sh::testing::list_files(dir)) EXPECT_NE(f.filename(), "r.json") << f;
  EXPECT_FALSE(std::filesystem::exists(report));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.mp4"));
  EXPECT_FALSE(std::filesystem::exists(dir / "v.avi"));
}

TEST(SimTool, WritesAVideo) {
  const auto refs = refs_file("simtool_video", 1.0);
  const auto video = refs.parent_path() / "run.mp4";
  const auto report = refs.parent_path() / "r.json";
  const auto r = run_tool("socialhumanoid-sim", {"--refs", refs.string(), "--video", video.string(), "--settle", "0.1",
                                                 "--tail", "0.1", "--report", report.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(std::filesystem::is_regular_file(video));
  EXPECT_GT(std::filesystem::file_size(video), 1000u);
  const nlohmann::json j = nlohmann::json::parse(sh::read_file(report));
  const double sim_s = j["metrics"]["sim_time_s"].get<double>();
  EXPECT_NEAR(j["metrics"]["video_frames"].get<int>(), sim_s * 25, 2);
  EXPECT_EQ(j["outputs"]["video"], video.string());
  // Only the video and the report: no temporary file left behind.
  EXPECT_EQ(sh::testing::list_files(refs.parent_path()).size(), 3u);  // refs.npz, run.mp4, r.json
}

}  // namespace
}  // namespace sh::control
