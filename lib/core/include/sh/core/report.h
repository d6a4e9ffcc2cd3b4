// The machine-readable report every job fills and writes with --report.
//
// One JSON document: {"job", "inputs", "config", "outputs", "timings_s", "metrics",
// "machine", "warnings"}. Tests read these files, so keys are stable.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace sh {

class Report {
 public:
  explicit Report(std::string job);

  nlohmann::json& doc() { return doc_; }
  const nlohmann::json& doc() const { return doc_; }
  nlohmann::json& inputs() { return doc_["inputs"]; }
  nlohmann::json& outputs() { return doc_["outputs"]; }
  nlohmann::json& config() { return doc_["config"]; }
  nlohmann::json& metrics() { return doc_["metrics"]; }
  void add_timing(const std::string& stage, double seconds);
  void add_warning(const std::string& text);

  // Written atomically, pretty-printed.
  void write(const std::filesystem::path& path) const;

 private:
  nlohmann::json doc_;
};

// Adds the time from construction to destruction under report.timings_s[stage].
class ScopedTimer {
 public:
  ScopedTimer(Report& report, std::string stage);
  ~ScopedTimer();
  double elapsed_s() const;

 private:
  Report& report_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sh
