#include "sh/core/files.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "sh/core/error.h"

namespace sh {
namespace fs = std::filesystem;

namespace {
std::atomic<int> g_temp_counter{0};
}

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  // Same folder as the target so the final rename never crosses file systems; a leading dot
  // and a .tmp suffix so a glob for outputs never picks up an unfinished file.
  const fs::path dir = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  temp_ = dir / ("." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                 std::to_string(g_temp_counter++));
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(target_.string(), "cannot create folder " + dir.string() + ": " + ec.message());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec)) throw Error(target_.string(), "nothing was written to " + temp_.string());
  fs::rename(temp_, target_, ec);
  if (ec) throw Error(target_.string(), "cannot rename the finished file into place: " + ec.message());
  committed_ = true;
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string(), std::string("cannot open for writing: ") + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw Error(path.string(), "write failed (disk full?)");
  }
  file.commit();
}

void require_file(const fs::path& path, bool non_empty) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw Error(path.string(), "no such file");
  if (fs::is_directory(status)) throw Error(path.string(), "is a folder, expected a file");
  if (!fs::is_regular_file(status)) throw Error(path.string(), "is not a regular file");
  if (non_empty && fs::file_size(path, ec) == 0) throw Error(path.string(), "file is empty");
}

std::string read_file(const fs::path& path) {
  require_file(path, /*non_empty=*/false);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw Error(path.string(), "read failed");
  return buffer.str();
}

}  // namespace sh
