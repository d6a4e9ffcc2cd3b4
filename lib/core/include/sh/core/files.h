// Whole-file reads and atomic writes.
//
// Outputs are never half-written: AtomicFile writes to a temporary name in the target's
// folder and renames it onto the target only in commit(); if commit() is not reached (an
// exception, a crash), the temporary file is removed by the destructor or left under a name
// that no reader mistakes for the output.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace sh {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  // Where to write: "<dir>/.<name>.tmp-<pid>-<n>" next to the target.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  // Renames the temporary file onto the target (creating the target's folder if needed).
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes bytes to path atomically (AtomicFile + commit).
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file; throws sh::Error naming the path if it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

// Throws sh::Error if path does not exist or is not a regular file, or (if non_empty) is empty.
void require_file(const std::filesystem::path& path, bool non_empty = true);

}  // namespace sh
