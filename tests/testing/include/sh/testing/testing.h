// Helpers shared by the tests.
#pragma once

#include <string>
#include <vector>

#include "sh/core/error.h"

#include <filesystem>
#include <string>
#include <vector>

namespace sh::testing {

// $SH_SHARED_DIR/data/<relative>, or empty if that file does not exist.
std::filesystem::path shared_data(const std::string& relative);

// Skips the current test (GTEST_SKIP) with a message naming the missing shared file.
#define SH_REQUIRE_SHARED(var, relative)                                                  \
  const std::filesystem::path var = ::sh::testing::shared_data(relative);                 \
  if (var.empty()) {                                                                      \
    GTEST_SKIP() << "needs ../shared/data/" << (relative) << " (shared data folder absent)"; \
  }

// A fresh empty folder for this test, removed at the end of the test program.
std::filesystem::path temp_dir(const std::string& name);

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs build/bin/<tool> with arguments (no shell), capturing output.
CommandResult run_tool(const std::string& tool, const std::vector<std::string>& args);

// Files in a folder (recursively), for "nothing was written" checks.
std::vector<std::filesystem::path> list_files(const std::filesystem::path& dir);

}  // namespace sh::testing

// Expects `statement` to throw sh::Error whose message contains every one of `parts`.
#define EXPECT_SH_ERROR(statement, ...)                                                     \
  do {                                                                                      \
    bool thrown_ = false;                                                                   \
    try {                                                                                   \
      statement;                                                                            \
    } catch (const ::sh::Error& e_) {                                                       \
      thrown_ = true;                                                                       \
      const std::string what_ = e_.what();                                                  \
      for (const std::string& part_ : std::vector<std::string>{__VA_ARGS__}) {              \
        EXPECT_NE(what_.find(part_), std::string::npos)                                     \
            << "message \"" << what_ << "\" lacks \"" << part_ << "\"";                     \
      }                                                                                     \
    }                                                                                       \
    EXPECT_TRUE(thrown_) << "expected sh::Error from " #statement;                          \
  } while (0)

