// The GMR tables as the project's config file, and the config's validation.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/retarget/config.h"
#include "sh/testing/testing.h"

namespace {

using sh::retarget::load_config;
using sh::retarget::parse_config;

const sh::retarget::MatchEntry& entry(const sh::retarget::RetargetConfig& c, const std::string& robot) {
  for (const auto& e : c.match) {
    if (e.robot_body == robot) return e;
  }
  throw std::runtime_error("no entry " + robot);
}

TEST(RetargetConfig, DefaultHoldsGmrsSmplxToG1Tables) {
  const auto c = load_config();
  ASSERT_EQ(c.match.size(), 14u);
  EXPECT_EQ(c.robot, "g1");
  EXPECT_DOUBLE_EQ(c.human_height_assumption, 1.8);
  const auto& pelvis = entry(c, "pelvis");
  EXPECT_EQ(pelvis.human_joint, "pelvis");
  EXPECT_EQ(pelvis.human, 0);
  EXPECT_DOUBLE_EQ(pelvis.pos_weight[0], 100);
  EXPECT_DOUBLE_EQ(pelvis.rot_weight[0], 10);
  EXPECT_DOUBLE_EQ(pelvis.pos_weight[1], 100);
  EXPECT_DOUBLE_EQ(pelvis.rot_weight[1], 5);
  EXPECT_NEAR(pelvis.rot_offset[0], 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(pelvis.scale, 0.9);
  const auto& toe = entry(c, "left_toe_link");
  EXPECT_EQ(toe.human_joint, "left_foot");
  EXPECT_DOUBLE_EQ(toe.rot_weight[1], 50);
  EXPECT_DOUBLE_EQ(toe.pos_offset.y(), 0.02);
  EXPECT_DOUBLE_EQ(entry(c, "right_toe_link").pos_offset.y(), -0.02);
  const auto& torso = entry(c, "torso_link");
  EXPECT_DOUBLE_EQ(torso.pos_weight[0], 0);
  EXPECT_DOUBLE_EQ(torso.pos_weight[1], 0);
  EXPECT_DOUBLE_EQ(torso.rot_weight[1], 10);
  const auto& wrist = entry(c, "left_wrist_yaw_link");
  EXPECT_DOUBLE_EQ(wrist.scale, 0.8);
  EXPECT_DOUBLE_EQ(wrist.pos_weight[0], 0);
  EXPECT_DOUBLE_EQ(wrist.pos_weight[1], 10);
  for (const auto& e : c.match) EXPECT_NEAR(e.rot_offset.norm(), 1.0, 1e-15) << e.robot_body;
  // Solver settings.
  EXPECT_DOUBLE_EQ(c.ik.damping, 0.5);
  EXPECT_DOUBLE_EQ(c.ik.lm_damping, 1.0);
  EXPECT_DOUBLE_EQ(c.ik.limit_gain, 0.95);
  EXPECT_DOUBLE_EQ(c.ik.stop_tolerance, 1e-3);
  EXPECT_EQ(c.ik.max_extra_solves, 10);
  EXPECT_DOUBLE_EQ(c.ik.velocity_limit, 0.0);
  EXPECT_EQ(c.ik_joint_limits.size(), 15u);
  EXPECT_DOUBLE_EQ(c.output.fps, 50.0);
}

TEST(RetargetConfig, FileAndOverridesMergeOverTheDefault) {
  const auto dir = sh::testing::temp_dir("retarget_config");
  const auto file = dir / "mine.json";
  std::ofstream(file) << R"({"ik": {"damping": 0.25}, "output": {"smoothing": {"type": "none"}}})";
  const auto c = load_config(file, {"ik.max_extra_solves=3", "output.fps=30"});
  EXPECT_DOUBLE_EQ(c.ik.damping, 0.25);
  EXPECT_EQ(c.ik.max_extra_solves, 3);
  EXPECT_DOUBLE_EQ(c.output.fps, 30);
  EXPECT_EQ(c.output.smoothing, sh::retarget::Smoothing::kNone);
  EXPECT_EQ(c.match.size(), 14u);  // untouched
  EXPECT_EQ(c.json["ik"]["damping"], 0.25);
}

TEST(RetargetConfig, RejectsBadDocumentsNamingTheKey) {
  auto expect_error = [](const std::string& set, const std::string& needle) {
    try {
      load_config({}, {set});
      ADD_FAILURE() << set << " was accepted";
    } catch (const sh::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("match.0.human=left_tail", "match[0].human");
  expect_error("match.0.rot_offset=[1,1,0,0]", "match[0].rot_offset");
  expect_error("match.3.stage2=[100]", "match[3].stage2");
  expect_error("ik.limit_gain=1.5", "ik.limit_gain");
  expect_error("ik.first_frame_base=sideways", "ik.first_frame_base");
  expect_error("output.smoothing.type=median", "output.smoothing.type");
  expect_error("output.fps=-50", "output.fps");
  expect_error("ik_joint_limits.left_elbow_joint=[2,1]", "ik_joint_limits.left_elbow_joint");
  nlohmann::json doc = sh::retarget::default_config_json();
  doc["scale"].erase("left_wrist");
  EXPECT_THROW(parse_config(doc, "x.json"), sh::Error);
  EXPECT_THROW(load_config("/nonexistent/retarget.json"), sh::Error);
}

}  // namespace
