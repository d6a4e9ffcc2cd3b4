#include "sh/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace sh {
namespace {

std::string format_seconds(double s) {
  if (s < 0) s = 0;
  const int total = static_cast<int>(s + 0.5);
  char buf[32];
  if (total >= 3600) {
    std::snprintf(buf, sizeof buf, "%d:%02d:%02d", total / 3600, (total / 60) % 60, total % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%d:%02d", total / 60, total % 60);
  }
  return buf;
}

}  // namespace

Progress::Progress(std::string label, int64_t total, double plain_interval_s)
    : label_(std::move(label)),
      total_(total),
      interval_(plain_interval_s),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() {
  if (!finished_ && tty_) std::fputc('\n', stderr);
}

void Progress::update(int64_t done, const std::string& status) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const bool last = done >= total_;
  if (!tty_ && !last && since_last < interval_) return;
  if (tty_ && !last && since_last < 0.1) return;
  last_ = now;
  const double frac = total_ > 0 ? double(done) / double(total_) : 1.0;
  const double left = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(frac * kWidth);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r%s [%s] %lld/%lld %s<%s %s\033[K", label_.c_str(), bar.c_str(),
                 static_cast<long long>(done), static_cast<long long>(total_),
                 format_seconds(elapsed).c_str(), format_seconds(left).c_str(), status.c_str());
  } else {
    std::fprintf(stderr, "%s: %lld/%lld elapsed %s left %s %s\n", label_.c_str(),
                 static_cast<long long>(done), static_cast<long long>(total_),
                 format_seconds(elapsed).c_str(), format_seconds(left).c_str(), status.c_str());
  }
  std::fflush(stderr);
}

void Progress::finish(const std::string& status) {
  if (finished_) return;
  last_ = std::chrono::steady_clock::time_point{};
  update(total_, status);
  if (tty_) std::fputc('\n', stderr);
  finished_ = true;
}

}  // namespace sh
