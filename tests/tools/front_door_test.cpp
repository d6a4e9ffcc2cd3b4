#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sh/core/files.h"
#include "sh/testing/testing.h"

using sh::testing::run_tool;

TEST(FrontDoor, HelpListsEveryJob) {
  const auto r = run_tool("socialhumanoid", {"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* job : {"data", "motion", "doctor", "demo"}) {
    EXPECT_NE(r.out.find(std::string("  ") + job + " "), std::string::npos) << job << " missing in:\n" << r.out;
  }
}

TEST(FrontDoor, RunsTheJobExecutableWithItsArguments) {
  // The job's own --help comes back through the front door: the arguments were passed on.
  const auto r = run_tool("socialhumanoid", {"motion", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("resample"), std::string::npos) << r.out;
}

TEST(FrontDoor, UnknownJobIsAClearError) {
  const auto r = run_tool("socialhumanoid", {"no-such-job"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown job 'no-such-job'"), std::string::npos) << r.err;
}

TEST(FrontDoor, NoArgumentsPrintsUsage) {
  const auto r = run_tool("socialhumanoid", {});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("usage: socialhumanoid <job>"), std::string::npos);
}

TEST(DoctorTool, ReportsOpenBlas) {
  const auto dir = sh::testing::temp_dir("doctor");
  const auto r = run_tool("socialhumanoid-doctor", {"--report", (dir / "d.json").string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto doc = nlohmann::json::parse(sh::read_file(dir / "d.json"));
  EXPECT_EQ(doc["metrics"]["blas"], "openblas");
}
