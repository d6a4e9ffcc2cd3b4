// Small BEAT2-like files built inside a test's temp folder: synthetic clips, wavs of any
// rate and channel count, and the broken files the readers must reject. Shared by
// test_datasets and test_tools (header only, so it joins neither glob).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "sh/datasets/beat2.h"
#include "sh/io/npy.h"

namespace sh::testing::beat2 {

// A clip of T frames: random joint rotations (|angle| < 0.9 rad), a root wandering around
// pelvis height, 300 betas and 100 expressions, as BEAT2 has.
inline motion::Clip make_clip(const std::string& id, int T, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  motion::Clip c;
  c.id = id;
  c.fps = 30;
  c.poses = motion::RowMatrixXd(T, 165);
  c.trans = motion::RowMatrixXd(T, 3);
  c.expressions = motion::RowMatrixXd(T, 100);
  c.betas = Eigen::VectorXd(300);
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < 165; ++k) c.poses(t, k) = u(rng);
    c.trans(t, 0) = 0.2 + 0.01 * t + 0.001 * u(rng);
    c.trans(t, 1) = 1.29 + 0.01 * u(rng);
    c.trans(t, 2) = -0.37 - 0.005 * t + 0.001 * u(rng);
    for (int k = 0; k < 100; ++k) c.expressions(t, k) = u(rng);
  }
  for (int k = 0; k < 300; ++k) c.betas(k) = u(rng);
  return c;
}

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// A canonical 16-bit PCM RIFF/WAVE file holding a 220 Hz tone.
inline void write_pcm16_wav(const std::filesystem::path& path, double seconds, int rate = 16000,
                            int channels = 1) {
  const uint32_t frames = static_cast<uint32_t>(std::lround(seconds * rate));
  const uint32_t data_bytes = frames * 2u * static_cast<uint32_t>(channels);
  std::string b;
  auto u32 = [&](uint32_t v) { for (int i = 0; i < 4; ++i) b += static_cast<char>((v >> (8 * i)) & 0xFF); };
  auto u16 = [&](uint16_t v) { b += static_cast<char>(v & 0xFF); b += static_cast<char>(v >> 8); };
  b += "RIFF";
  u32(36 + data_bytes);
  b += "WAVEfmt ";
  u32(16);
  u16(1);  // PCM
  u16(static_cast<uint16_t>(channels));
  u32(static_cast<uint32_t>(rate));
  u32(static_cast<uint32_t>(rate * channels * 2));
  u16(static_cast<uint16_t>(channels * 2));
  u16(16);
  b += "data";
  u32(data_bytes);
  for (uint32_t i = 0; i < frames; ++i) {
    const auto s = static_cast<int16_t>(8000 * std::sin(2 * M_PI * 220.0 * i / rate));
    for (int c = 0; c < channels; ++c) u16(static_cast<uint16_t>(s));
  }
  write_bytes(path, b);
}

// A long-format Praat TextGrid with one empty "words" tier ending at `seconds`.
inline void write_textgrid(const std::filesystem::path& path, double seconds) {
  const std::string x = std::to_string(seconds);
  write_bytes(path, "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = " + x +
                        "\ntiers? <exists>\nsize = 1\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n"
                        "        name = \"words\"\n        xmin = 0\n        xmax = " + x +
                        "\n        intervals: size = 1\n        intervals [1]:\n            xmin = 0\n"
                        "            xmax = " + x + "\n            text = \"\"\n");
}

// A clip's npz with arbitrary members (to build wrong shapes, missing keys, NaN).
inline io::NpzMembers beat2_members(const motion::Clip& c) {
  io::NpzMembers m;
  m["poses"] = io::make_array(c.poses, io::DType::kF4);
  m["trans"] = io::make_array(c.trans, io::DType::kF8);
  m["betas"] = io::make_vector(std::vector<double>(c.betas.data(), c.betas.data() + c.betas.size()));
  m["expressions"] = io::make_array(c.expressions, io::DType::kF8);
  m["model"] = io::make_string("smplx2020");
  m["gender"] = io::make_string("neutral");
  m["mocap_frame_rate"] = io::make_scalar(30, io::DType::kI4);
  return m;
}

// The broken npz files the tests feed to the readers and the tool.
inline void write_empty_npz(const std::filesystem::path& p) { write_bytes(p, ""); }
inline void write_truncated_npz(const std::filesystem::path& p) {
  const std::filesystem::path whole = p.parent_path() / ("whole_" + p.filename().string());
  datasets::write_beat2_npz(whole, make_clip("x", 40));
  const std::string bytes = read_bytes(whole);
  std::filesystem::remove(whole);
  write_bytes(p, bytes.substr(0, bytes.size() / 2));
}
inline void write_wrong_shape_npz(const std::filesystem::path& p) {
  motion::Clip c = make_clip("x", 10);
  io::NpzMembers m = beat2_members(c);
  m["poses"] = io::make_array(motion::RowMatrixXd::Zero(10, 163), io::DType::kF4);
  io::write_npz(p, m, false);
}
inline void write_nan_npz(const std::filesystem::path& p, int frame = 3) {
  motion::Clip c = make_clip("x", 10);
  c.poses(frame, 7) = std::nan("");
  io::write_npz(p, beat2_members(c), false);
}

// An MP3 (stereo, 44.1 kHz) saved under `p` (a .wav name); false if ffmpeg is not installed.
inline bool write_mp3_as_wav(const std::filesystem::path& p) {
  if (!std::filesystem::exists("/usr/bin/ffmpeg")) return false;
  const std::filesystem::path mp3 = p.parent_path() / "tone_tmp.mp3";
  const std::string cmd = "/usr/bin/ffmpeg -loglevel error -y -f lavfi -i sine=frequency=440:duration=1 "
                          "-ac 2 -ar 44100 -c:a libmp3lame '" + mp3.string() + "' </dev/null >/dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(mp3)) return false;
  std::filesystem::rename(mp3, p);
  return true;
}

}  // namespace sh::testing::beat2
