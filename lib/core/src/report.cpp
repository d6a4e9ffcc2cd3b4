#include "sh/core/report.h"

#include "sh/core/files.h"
#include "sh/core/runtime.h"

namespace sh {

Report::Report(std::string job) {
  doc_ = nlohmann::json::object();
  doc_["job"] = std::move(job);
  doc_["inputs"] = nlohmann::json::object();
  doc_["config"] = nlohmann::json::object();
  doc_["outputs"] = nlohmann::json::object();
  doc_["timings_s"] = nlohmann::json::object();
  doc_["metrics"] = nlohmann::json::object();
  doc_["warnings"] = nlohmann::json::array();
  doc_["machine"] = machine_summary();
}

void Report::add_timing(const std::string& stage, double seconds) {
  auto& t = doc_["timings_s"][stage];
  t = t.is_number() ? t.get<double>() + seconds : seconds;
}

void Report::add_warning(const std::string& text) { doc_["warnings"].push_back(text); }

void Report::write(const std::filesystem::path& path) const {
  write_file_atomic(path, doc_.dump(2) + "\n");
}

ScopedTimer::ScopedTimer(Report& report, std::string stage)
    : report_(report), stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}

double ScopedTimer::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

ScopedTimer::~ScopedTimer() { report_.add_timing(stage_, elapsed_s()); }

}  // namespace sh
