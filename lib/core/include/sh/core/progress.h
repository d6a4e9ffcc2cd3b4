// Progress for jobs longer than a second: a bar redrawn in place on a terminal, plain
// "label: i/n" lines (at most one per `plain_interval_s`) when stderr is not a terminal.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace sh {

class Progress {
 public:
  Progress(std::string label, int64_t total, double plain_interval_s = 5.0);
  ~Progress();
  // Sets the done count and an optional status text (loss, rate...).
  void update(int64_t done, const std::string& status = "");
  void finish(const std::string& status = "");

 private:
  std::string label_;
  int64_t total_;
  double interval_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace sh
