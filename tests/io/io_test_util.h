// Helpers for the lib/io tests: byte files, hand-made zips and WAVs, Python fixtures.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "sh/core/error.h"
#include "sh/testing/testing.h"

namespace sh::io::test {

namespace fs = std::filesystem;

inline void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

inline std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// EXPECT_SH_ERROR comes from sh/testing/testing.h.

// --- little-endian byte building ------------------------------------------------------------

inline void put_u16(std::string& s, uint32_t v) {
  s.push_back(static_cast<char>(v & 0xFF));
  s.push_back(static_cast<char>((v >> 8) & 0xFF));
}
inline void put_u32(std::string& s, uint32_t v) {
  put_u16(s, v & 0xFFFF);
  put_u16(s, v >> 16);
}
template <typename T>
void put_raw(std::string& s, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  s.append(buf, sizeof(T));
}

// CRC-32 (zip's polynomial 0xEDB88320), so the tests can build zips without libzip.
inline uint32_t crc32_of(const std::string& data) {
  uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char c : data) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// A zip with stored (uncompressed) members, written by hand: lets a test put any bytes in a
// member (bad .npy headers, pickles, text files) inside an otherwise valid archive.
inline std::string make_stored_zip(const std::vector<std::pair<std::string, std::string>>& members) {
  std::string out, central;
  for (const auto& [name, data] : members) {
    const uint32_t offset = static_cast<uint32_t>(out.size());
    const uint32_t crc = crc32_of(data);
    put_u32(out, 0x04034b50);
    put_u16(out, 20);  // version needed
    put_u16(out, 0);   // flags
    put_u16(out, 0);   // stored
    put_u16(out, 0);   // time
    put_u16(out, 0x21);  // date 1980-01-01
    put_u32(out, crc);
    put_u32(out, static_cast<uint32_t>(data.size()));
    put_u32(out, static_cast<uint32_t>(data.size()));
    put_u16(out, static_cast<uint32_t>(name.size()));
    put_u16(out, 0);
    out += name;
    out += data;

    put_u32(central, 0x02014b50);
    put_u16(central, 20);  // made by
    put_u16(central, 20);  // needed
    put_u16(central, 0);
    put_u16(central, 0);
    put_u16(central, 0);
    put_u16(central, 0x21);
    put_u32(central, crc);
    put_u32(central, static_cast<uint32_t>(data.size()));
    put_u32(central, static_cast<uint32_t>(data.size()));
    put_u16(central, static_cast<uint32_t>(name.size()));
    put_u16(central, 0);  // extra
    put_u16(central, 0);  // comment
    put_u16(central, 0);  // disk
    put_u16(central, 0);  // internal attributes
    put_u32(central, 0);  // external attributes
    put_u32(central, offset);
    central += name;
  }
  const uint32_t cd_offset = static_cast<uint32_t>(out.size());
  out += central;
  put_u32(out, 0x06054b50);
  put_u16(out, 0);
  put_u16(out, 0);
  put_u16(out, static_cast<uint32_t>(members.size()));
  put_u16(out, static_cast<uint32_t>(members.size()));
  put_u32(out, static_cast<uint32_t>(central.size()));
  put_u32(out, cd_offset);
  put_u16(out, 0);
  return out;
}

// A WAV file written by hand (RIFF, or WAVE_FORMAT_EXTENSIBLE when `extensible`), so tests can
// check what libsndfile gives back against bytes they made themselves.
// format_tag: 1 = integer PCM, 3 = IEEE float. `samples` is interleaved, already encoded.
inline std::string make_wav(int sample_rate, int channels, int bits, int format_tag, const std::string& samples,
                            bool extensible = false) {
  std::string fmt;
  put_u16(fmt, extensible ? 0xFFFE : static_cast<uint32_t>(format_tag));
  put_u16(fmt, static_cast<uint32_t>(channels));
  put_u32(fmt, static_cast<uint32_t>(sample_rate));
  const uint32_t block = static_cast<uint32_t>(channels * bits / 8);
  put_u32(fmt, static_cast<uint32_t>(sample_rate) * block);
  put_u16(fmt, block);
  put_u16(fmt, static_cast<uint32_t>(bits));
  if (extensible) {
    put_u16(fmt, 22);
    put_u16(fmt, static_cast<uint32_t>(bits));  // valid bits
    put_u32(fmt, channels == 2 ? 0x3 : 0x4);    // channel mask
    // SubFormat GUID: the format tag followed by the fixed tail 0000-0010-8000-00AA00389B71.
    put_u16(fmt, static_cast<uint32_t>(format_tag));
    const unsigned char tail[14] = {0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80,
                                    0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71};
    fmt.append(reinterpret_cast<const char*>(tail), sizeof tail);
  }
  std::string out = "RIFF";
  put_u32(out, static_cast<uint32_t>(4 + 8 + fmt.size() + 8 + samples.size()));
  out += "WAVE";
  out += "fmt ";
  put_u32(out, static_cast<uint32_t>(fmt.size()));
  out += fmt;
  out += "data";
  put_u32(out, static_cast<uint32_t>(samples.size()));
  out += samples;
  return out;
}

// The "data" chunk of a RIFF WAV, found by walking the chunks.
inline std::string wav_data_chunk(const std::string& wav) {
  std::size_t pos = 12;
  while (pos + 8 <= wav.size()) {
    uint32_t size = 0;
    std::memcpy(&size, wav.data() + pos + 4, 4);
    if (wav.compare(pos, 4, "data") == 0) return wav.substr(pos + 8, size);
    pos += 8 + size + (size & 1);
  }
  return {};
}

// --- Python (Debian's python3-numpy) for fixtures -------------------------------------------

inline bool have_numpy() {
  static const int cached = [] {
    if (!fs::exists("/usr/bin/python3")) return 0;
    const auto r = ::sh::testing::run_tool("/usr/bin/python3", {"-c", "import numpy"});
    return r.exit_code == 0 ? 1 : 0;
  }();
  return cached == 1;
}

#define SH_REQUIRE_NUMPY()                                                      \
  if (!::sh::io::test::have_numpy()) {                                         \
    GTEST_SKIP() << "needs /usr/bin/python3 with numpy (Debian python3-numpy)"; \
  }

// Runs a Python script with arguments; the script's stdout/stderr come back for messages.
inline ::sh::testing::CommandResult run_python(const std::string& script, const std::vector<std::string>& args = {}) {
  std::vector<std::string> argv{"-c", script};
  argv.insert(argv.end(), args.begin(), args.end());
  return ::sh::testing::run_tool("/usr/bin/python3", argv);
}

inline bool have_program(const std::string& path) { return fs::exists(path); }

// For the corruption tests of the readers: runs read(path), which reads the file and checks what
// it got. True when it read; false when it threw an sh::Error naming the file. Any other
// exception, or an sh::Error that does not name the file, fails the test.
template <typename Read>
bool reads_or_names_file(const fs::path& path, const std::string& trial, Read read) {
  try {
    read(path);
    return true;
  } catch (const ::sh::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << trial << ": " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << trial << ": not an sh::Error: " << e.what();
  }
  return false;
}

}  // namespace sh::io::test
