// C3D reading and writing: the two real Vicon files, a hand-built file that takes every reader
// branch, round trips through all processors and storages, every error, and corruption trials.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <random>

#include "io_test_util.h"
#include "sh/io/c3d.h"

namespace sh::io {
namespace {

using test::put_u16;

float le_float(const std::string& bytes, std::size_t offset) {
  float v;
  std::memcpy(&v, bytes.data() + offset, 4);
  return v;
}

int count_gaps(const MarkerTrajectories& m) {
  int gaps = 0;
  for (int t = 0; t < m.num_frames(); ++t) {
    for (int k = 0; k < m.num_markers(); ++k) gaps += m.valid(t, k) ? 0 : 1;
  }
  return gaps;
}

void expect_in_box(const MarkerTrajectories& m, double half_width_m) {
  for (int t = 0; t < m.num_frames(); ++t) {
    for (int k = 0; k < m.num_markers(); ++k) {
      if (m.valid(t, k)) {
        ASSERT_LT(m.at(t, k).cwiseAbs().maxCoeff(), half_width_m) << "frame " << t << " marker " << k;
      }
    }
  }
}

// --- the real files --------------------------------------------------------------------------

TEST(C3dRead, ViconNexusMarkersAndAnalogs) {
  SH_REQUIRE_SHARED(path, "mocap/markers_analogs.c3d");
  const C3dFile f = read_c3d(path);
  EXPECT_EQ(f.processor, "intel");
  EXPECT_TRUE(f.float_storage);
  EXPECT_NEAR(f.point_scale, 0.01, 1e-7);
  const MarkerTrajectories& m = f.points;
  ASSERT_EQ(m.num_markers(), 51);
  ASSERT_EQ(m.num_frames(), 580);
  EXPECT_EQ(m.rate_hz, 100.0);
  EXPECT_EQ(m.first_frame, 1);
  EXPECT_EQ(m.source_units, "mm");
  EXPECT_EQ(m.up_axis, 'z');
  EXPECT_EQ(m.labels[0], "boite:gauche_ext");
  EXPECT_EQ(m.labels[8], "Daphnee:ASISr");
  EXPECT_EQ(m.labels[50], "Daphnee:LATH");
  EXPECT_EQ(m.find("WRIST"), 46);
  EXPECT_EQ(count_gaps(m), 305);  // points whose 4th word is -1
  expect_in_box(m, 5.0);
  // Frame 0, marker 0, X: the float at the data start (block 29), in mm.
  const std::string raw = test::read_bytes(path);
  EXPECT_FLOAT_EQ(static_cast<float>(m.positions(0, 0) * 1000), le_float(raw, 28 * 512));
  ASSERT_EQ(f.residuals.rows(), 580);
  ASSERT_EQ(f.residuals.cols(), 51);
  EXPECT_EQ((f.residuals.array() < 0).count(), 305);

  ASSERT_EQ(f.analog.num_channels(), 38);
  EXPECT_EQ(f.analog.rate_hz, 2000.0);
  EXPECT_EQ(f.analog.samples.rows(), 580 * 20);
  EXPECT_EQ(f.analog.samples.cols(), 38);
  EXPECT_EQ(f.analog.labels[0], "Voltage.1");
  EXPECT_EQ(f.analog.units[0], "V");
  EXPECT_GT(f.analog.samples.col(0).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT(f.analog.samples.cwiseAbs().maxCoeff(), 10.0);  // volts

  const C3dFile skipped = read_c3d(path, C3dOptions{false});
  EXPECT_EQ(skipped.analog.samples.size(), 0);
  EXPECT_EQ(skipped.analog.num_channels(), 38);
  EXPECT_EQ(skipped.analog.rate_hz, 2000.0);
  EXPECT_EQ(skipped.points.positions.cwiseEqual(m.positions).count() + 3 * 305, m.positions.size());
}

TEST(C3dRead, OpenSimWalkingTrial) {
  SH_REQUIRE_SHARED(path, "mocap/walking2.c3d");
  const C3dFile f = read_c3d(path);
  const MarkerTrajectories& m = f.points;
  ASSERT_EQ(m.num_markers(), 44);
  ASSERT_EQ(m.num_frames(), 1249);
  EXPECT_EQ(m.rate_hz, 250.0);
  EXPECT_TRUE(f.float_storage);
  EXPECT_EQ(m.labels[0], "RTH1");
  EXPECT_GE(m.find("LASI"), 0);
  EXPECT_GE(m.find("RASI"), 0);
  EXPECT_EQ(m.labels[43], "RKJC");
  EXPECT_EQ(count_gaps(m), 27567);  // all-zero coordinates with residual -1 in the file
  expect_in_box(m, 10.0);
  ASSERT_EQ(f.analog.num_channels(), 12);
  EXPECT_EQ(f.analog.rate_hz, 2000.0);
  EXPECT_EQ(f.analog.samples.rows(), 1249 * 8);
  EXPECT_EQ(f.analog.labels[2], "Fz1");
  EXPECT_EQ(f.analog.units[2], "N");
  EXPECT_LT(f.analog.samples.col(2).minCoeff(), -500.0);  // body weight on the plate
}

// --- a hand-built file ----------------------------------------------------------------------

std::string chars(const std::vector<std::string>& values, std::size_t length) {
  std::string s;
  for (const std::string& v : values) s += v + std::string(length - v.size(), ' ');
  return s;
}
std::string i16s(const std::vector<int>& values) {
  std::string s;
  for (int v : values) put_u16(s, static_cast<uint32_t>(v) & 0xFFFF);
  return s;
}
std::string f32s(const std::vector<float>& values) {
  std::string s;
  for (float v : values) test::put_raw(s, v);
  return s;
}
std::string record(int id, const std::string& name, const std::string& body, bool locked = false) {
  std::string r;
  r.push_back(static_cast<char>(locked ? -static_cast<int>(name.size()) : static_cast<int>(name.size())));
  r.push_back(static_cast<char>(id));
  r += name;
  put_u16(r, static_cast<uint32_t>(2 + body.size()));
  return r + body;
}
std::string group(int id, const std::string& name, bool locked = false) { return record(-id, name, std::string(1, '\0'), locked); }
std::string param(int group_id, const std::string& name, int type, const std::vector<int>& dims, const std::string& data) {
  std::string body;
  body.push_back(static_cast<char>(type));
  body.push_back(static_cast<char>(dims.size()));
  for (int d : dims) body.push_back(static_cast<char>(d));
  return record(group_id, name, body + data + std::string(1, '\0'));
}

// Intel, int16 points (scale 0.5 cm), 3 points over 4 frames (the header says 2; POINT:FRAMES
// says 4), header word 9 = 0 so POINT:DATA_START places the data, records out of order,
// LABELS2, unsigned analog with offsets. Fields are there for the error tests to spoil.
struct HandBuilt {
  int header_points = 3, header_analog = 4, data_block_word = 0, analog_word10 = 2, processor = 84, blocks = 2;
  float point_rate = 50;
  std::string units = "CM";  // read back as "cm"
  bool with_used = true;
  int used = 3;
  int header_last = 11;

  std::string bytes() const {
    std::string h(512, '\0');
    h[0] = 2;
    h[1] = 0x50;
    auto word = [&](int w, int v) {
      h[2 * (w - 1)] = static_cast<char>(v & 0xFF);
      h[2 * (w - 1) + 1] = static_cast<char>((v >> 8) & 0xFF);
    };
    word(2, header_points);
    word(3, header_analog);
    word(4, 10);
    word(5, header_last);
    word(6, 5);
    const float scale = 0.5f, rate = 50.0f;
    std::memcpy(&h[12], &scale, 4);
    word(9, data_block_word);
    word(10, analog_word10);
    std::memcpy(&h[20], &rate, 4);

    std::string p;
    if (with_used) p += param(1, "USED", 2, {}, i16s({used}));  // before its group's record
    p += group(1, "POINT", true);
    p += param(1, "LABELS", -1, {8, 2}, chars({"Sub:LASI", "Sub:RASI"}, 8));
    p += param(1, "LABELS2", -1, {8, 1}, chars({"C7"}, 8));
    p += param(1, "DESCRIPTIONS", -1, {10, 3}, chars({"left", "right", "neck"}, 10));
    p += param(1, "UNITS", -1, {static_cast<int>(units.size())}, units);
    p += param(1, "SCALE", 4, {}, f32s({0.5f}));
    p += param(1, "RATE", 4, {}, f32s({point_rate}));
    p += param(1, "FRAMES", 2, {}, i16s({4}));
    p += param(1, "DATA_START", 2, {}, i16s({4}));
    p += param(1, "Y_SCREEN", -1, {2}, "+Y");
    p += param(1, "FLAGS", 1, {3}, std::string("\x01\x02\x03", 3));
    p += param(9, "ORPHAN", 2, {}, i16s({1}));  // no group 9: ignored
    p += group(2, "ANALOG");
    p += param(2, "USED", 2, {}, i16s({2}));
    p += param(2, "LABELS", -1, {4, 2}, chars({"EMG1", "EMG2"}, 4));
    p += param(2, "UNITS", -1, {1, 2}, "VV");
    p += param(2, "SCALE", 4, {2}, f32s({0.01f, 0.02f}));
    p += param(2, "OFFSET", 2, {2}, i16s({2048, 2048}));
    p += param(2, "GEN_SCALE", 4, {}, f32s({2.0f}));
    p += param(2, "FORMAT", -1, {8}, "UNSIGNED");
    std::string section;
    section += '\x01';
    section += '\x50';
    section += static_cast<char>(blocks);
    section += static_cast<char>(processor);
    section += p;
    EXPECT_LE(section.size(), 1024u);
    section.resize(1024, '\0');

    std::string data;
    for (int t = 0; t < 4; ++t) {
      for (int m = 0; m < 3; ++m) {
        std::vector<int> w{100 * (m + 1) + t, -50 * (m + 1) - t, 20 + t, (0x05 << 8) | (3 + m)};
        if (t == 1 && m == 1) w[3] = -1;
        if (t == 2 && m == 2) w = {0, 0, 0, 0};
        data += i16s(w);
      }
      for (int s = 0; s < 2; ++s) data += i16s({2048 + 10 * t + s, 40000 + 10 * t + s});
    }
    return h + section + data;
  }
};

TEST(C3dRead, HandBuiltFileTakesEveryBranch) {
  const auto dir = sh::testing::temp_dir("c3d_hand");
  test::write_bytes(dir / "hand.c3d", HandBuilt().bytes());
  const C3dFile f = read_c3d(dir / "hand.c3d");
  const MarkerTrajectories& m = f.points;
  EXPECT_FALSE(f.float_storage);
  EXPECT_EQ(f.point_scale, 0.5);
  EXPECT_EQ(f.max_interpolation_gap, 5);
  ASSERT_EQ(m.num_markers(), 3);
  ASSERT_EQ(m.num_frames(), 4);
  EXPECT_EQ(m.labels, (std::vector<std::string>{"Sub:LASI", "Sub:RASI", "C7"}));
  EXPECT_EQ(m.descriptions, (std::vector<std::string>{"left", "right", "neck"}));
  EXPECT_EQ(m.source_units, "cm");
  EXPECT_EQ(m.up_axis, 'y');
  EXPECT_EQ(m.first_frame, 10);
  EXPECT_EQ(m.rate_hz, 50.0);
  for (int t = 0; t < 4; ++t) {
    for (int k = 0; k < 3; ++k) {
      SCOPED_TRACE("frame " + std::to_string(t) + " point " + std::to_string(k));
      if ((t == 1 && k == 1) || (t == 2 && k == 2)) {
        EXPECT_FALSE(m.valid(t, k));
        EXPECT_EQ(f.residuals(t, k), -1);
        continue;
      }
      const double cm_to_m = 0.5 * 0.01;  // one int16 step
      EXPECT_NEAR(m.at(t, k).x(), (100 * (k + 1) + t) * cm_to_m, 1e-12);
      EXPECT_NEAR(m.at(t, k).y(), (-50 * (k + 1) - t) * cm_to_m, 1e-12);
      EXPECT_NEAR(m.at(t, k).z(), (20 + t) * cm_to_m, 1e-12);
      EXPECT_NEAR(f.residuals(t, k), (3 + k) * cm_to_m, 1e-12);  // camera mask byte dropped
    }
  }
  const AnalogChannels& a = f.analog;
  ASSERT_EQ(a.num_channels(), 2);
  EXPECT_EQ(a.labels[1], "EMG2");
  EXPECT_EQ(a.units[0], "V");
  EXPECT_EQ(a.rate_hz, 100.0);  // no ANALOG:RATE: point rate x 2 samples per frame
  ASSERT_EQ(a.samples.rows(), 8);
  for (int t = 0; t < 4; ++t) {
    for (int s = 0; s < 2; ++s) {
      EXPECT_NEAR(a.samples(2 * t + s, 0), (10 * t + s) * 0.01 * 2, 1e-6);
      EXPECT_NEAR(a.samples(2 * t + s, 1), (40000 + 10 * t + s - 2048) * 0.02 * 2, 1e-4);  // read unsigned
    }
  }
}

TEST(C3dRead, ErrorsNameTheFileAndTheProblem) {
  const auto dir = sh::testing::temp_dir("c3d_errors");
  const auto file = dir / "bad.c3d";
  auto expect_error = [&](const std::string& bytes, const std::string& part) {
    test::write_bytes(file, bytes);
    EXPECT_SH_ERROR(read_c3d(file), file.string(), part);
  };
  const std::string good = HandBuilt().bytes();
  expect_error(good.substr(0, 300), "truncated header");
  std::string not_c3d = good;
  not_c3d[1] = 0x51;
  expect_error(not_c3d, "not a C3D file");
  expect_error(good.substr(0, 1000), "truncated parameter section");
  HandBuilt b;
  b.processor = 83;
  expect_error(b.bytes(), "unknown processor type 83");
  b = HandBuilt();
  b.with_used = false;
  expect_error(b.bytes(), "POINT:USED is missing");
  b = HandBuilt();
  b.used = 2;
  expect_error(b.bytes(), "POINT:USED says 2");
  b = HandBuilt();
  b.header_last = 1000;
  expect_error(b.bytes(), "truncated data");
  b = HandBuilt();
  b.point_rate = std::nanf("");
  expect_error(b.bytes(), "POINT:RATE");
  b = HandBuilt();
  b.units = "in";
  expect_error(b.bytes(), "POINT:UNITS 'in'");
  b = HandBuilt();
  b.analog_word10 = 3;
  expect_error(b.bytes(), "header word 10");
  b = HandBuilt();
  b.header_analog = 5;
  expect_error(b.bytes(), "not a multiple of ANALOG:USED");
  b = HandBuilt();
  b.data_block_word = 2;  // inside the parameters; POINT:DATA_START is then used
  test::write_bytes(file, b.bytes());
  EXPECT_EQ(read_c3d(file).points.num_frames(), 4);

  // The first record (POINT:USED at byte 516) points far past the section.
  std::string runaway = good;
  runaway[516 + 2 + 4] = '\xF0';
  runaway[516 + 2 + 5] = '\x7F';
  expect_error(runaway, "past the end of the parameter section");
  std::string bad_type = good;
  bad_type[516 + 2 + 4 + 2] = 3;
  expect_error(bad_type, "unknown type 3");
  std::string huge_dims = good;  // POINT:LABELS dims [8, 2] -> [255, 255]
  const std::size_t labels_name = huge_dims.find("LABELS");
  huge_dims[labels_name + 6 + 2 + 2] = '\xFF';
  huge_dims[labels_name + 6 + 2 + 3] = '\xFF';
  expect_error(huge_dims, "runs past the end of the parameter section");
  EXPECT_SH_ERROR(read_c3d(dir / "missing.c3d"), "missing.c3d");
}

// --- writing ---------------------------------------------------------------------------------

MarkerTrajectories synthetic_markers(int markers, int frames, std::mt19937& rng) {
  MarkerTrajectories m;
  std::uniform_real_distribution<double> coord(-1.8, 1.8);
  for (int k = 0; k < markers; ++k) {
    m.labels.push_back("Subject:M" + std::to_string(k));
    m.descriptions.push_back(k % 2 ? "marker " + std::to_string(k) : "");
  }
  m.rate_hz = 120;
  m.first_frame = 17;
  m.source_units = "mm";
  m.up_axis = 'y';
  m.positions.resize(frames, 3 * markers);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < markers; ++k) m.set(t, k, Eigen::Vector3d(coord(rng), coord(rng), coord(rng) + 2.0));
  }
  for (int t = 3; t < 9 && t < frames; ++t) m.clear(t, 1);  // a gap
  if (frames > 0 && markers > 2) m.clear(frames - 1, 2);
  return m;
}

TEST(C3dWrite, RoundTripsEveryProcessorAndStorage) {
  const auto dir = sh::testing::temp_dir("c3d_roundtrip");
  std::mt19937 rng(7);
  const MarkerTrajectories m = synthetic_markers(5, 40, rng);
  AnalogChannels analog;
  analog.labels = {"Fz", "EMG"};
  analog.units = {"N", "V"};
  analog.rate_hz = 480;
  analog.samples = motion::RowMatrixXd::Random(160, 2);
  analog.samples.col(0) *= 800.0;
  for (const std::string processor : {"intel", "dec", "mips"}) {
    for (const bool float_storage : {true, false}) {
      SCOPED_TRACE(processor + (float_storage ? " float" : " int16"));
      const auto path = dir / (processor + (float_storage ? "_float.c3d" : "_int.c3d"));
      write_c3d(path, m, C3dWriteOptions{processor, float_storage, 0}, &analog);
      const std::string raw = test::read_bytes(path);
      ASSERT_EQ(raw.size() % 512, 0u);
      EXPECT_EQ(static_cast<uint8_t>(raw[512 + 3]), processor == "intel" ? 84 : processor == "dec" ? 85 : 86);
      // Header word 2 (5 points) and the rate (120.0) in the processor's own coding.
      const std::string rate_bytes = raw.substr(20, 4);
      if (processor == "mips") {
        EXPECT_EQ(raw.substr(2, 2), std::string("\x00\x05", 2));
        EXPECT_EQ(rate_bytes, std::string("\x42\xF0\x00\x00", 4));
      } else {
        EXPECT_EQ(raw.substr(2, 2), std::string("\x05\x00", 2));
        EXPECT_EQ(rate_bytes, processor == "intel" ? std::string("\x00\x00\xF0\x42", 4) : std::string("\xF0\x43\x00\x00", 4));
      }

      const C3dFile f = read_c3d(path);
      EXPECT_EQ(f.processor, processor);
      EXPECT_EQ(f.float_storage, float_storage);
      ASSERT_EQ(f.points.num_markers(), 5);
      ASSERT_EQ(f.points.num_frames(), 40);
      EXPECT_EQ(f.points.labels, m.labels);
      EXPECT_EQ(f.points.descriptions, m.descriptions);
      EXPECT_EQ(f.points.rate_hz, 120.0);
      EXPECT_EQ(f.points.first_frame, 17);
      EXPECT_EQ(f.points.source_units, "mm");
      EXPECT_EQ(f.points.up_axis, 'y');
      const double tolerance = float_storage ? 1e-6 : f.point_scale / 2 * 0.001 + 1e-12;
      const double largest_mm = m.positions.array().isNaN().select(0.0, m.positions.array().abs()).maxCoeff() * 1000;
      EXPECT_NEAR(f.point_scale, largest_mm / 32000, 1e-6);  // chosen from the data range
      for (int t = 0; t < 40; ++t) {
        for (int k = 0; k < 5; ++k) {
          ASSERT_EQ(f.points.valid(t, k), m.valid(t, k)) << t << " " << k;
          if (m.valid(t, k)) {
            ASSERT_LT((f.points.at(t, k) - m.at(t, k)).cwiseAbs().maxCoeff(), tolerance) << t << " " << k;
          }
          if (!m.valid(t, k)) {
            EXPECT_EQ(f.residuals(t, k), -1);
          }
        }
      }
      ASSERT_EQ(f.analog.num_channels(), 2);
      EXPECT_EQ(f.analog.labels, analog.labels);
      EXPECT_EQ(f.analog.units, analog.units);
      EXPECT_EQ(f.analog.rate_hz, 480.0);
      ASSERT_EQ(f.analog.samples.rows(), 160);
      for (int c = 0; c < 2; ++c) {
        const double peak = analog.samples.col(c).cwiseAbs().maxCoeff();
        const double analog_tolerance = float_storage ? peak * 1e-6 : peak / 32000 / 2 * (1 + 1e-6) + 1e-9;
        EXPECT_LT((f.analog.samples.col(c) - analog.samples.col(c)).cwiseAbs().maxCoeff(), analog_tolerance);
      }
    }
  }
}

TEST(C3dWrite, ManyLabelsSpillIntoLabels2AndUnitsConvert) {
  const auto dir = sh::testing::temp_dir("c3d_many");
  std::mt19937 rng(3);
  MarkerTrajectories m = synthetic_markers(300, 3, rng);
  m.source_units = "cm";
  write_c3d(dir / "many.c3d", m, C3dWriteOptions{"intel", false, 0.05});
  const C3dFile f = read_c3d(dir / "many.c3d");
  EXPECT_EQ(f.points.labels, m.labels);
  EXPECT_EQ(f.points.source_units, "cm");
  EXPECT_EQ(f.point_scale, static_cast<double>(0.05f));
  EXPECT_EQ(f.analog.num_channels(), 0);
  for (int k = 0; k < 300; ++k) {
    if (m.valid(0, k)) {
      ASSERT_LT((f.points.at(0, k) - m.at(0, k)).cwiseAbs().maxCoeff(), 0.05 * 0.01 / 2 + 1e-12);
    }
  }
}

TEST(C3dWrite, RejectsWhatItCannotWrite) {
  const auto dir = sh::testing::temp_dir("c3d_write_errors");
  std::mt19937 rng(5);
  const MarkerTrajectories m = synthetic_markers(3, 10, rng);
  const auto out = dir / "out.c3d";
  EXPECT_SH_ERROR(write_c3d(out, m, C3dWriteOptions{"vax", true, 0}), "out.c3d", "unknown C3D processor 'vax'");
  EXPECT_SH_ERROR(write_c3d(out, m, C3dWriteOptions{"intel", false, 0.001}), "out.c3d", "cannot hold");
  MarkerTrajectories wrong = m;
  wrong.labels.pop_back();
  EXPECT_SH_ERROR(write_c3d(out, wrong), "out.c3d", "columns");
  wrong = m;
  wrong.source_units = "in";
  EXPECT_SH_ERROR(write_c3d(out, wrong), "units 'in'");
  AnalogChannels analog;
  analog.rate_hz = 1000;  // not a multiple of 120
  analog.samples = motion::RowMatrixXd::Zero(83, 1);
  EXPECT_SH_ERROR(write_c3d(out, m, {}, &analog), "whole multiple");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(C3dVaxFloat, KnownPatternsAndRoundTrip) {
  auto encode = [](float v) {
    uint8_t b[4];
    c3d_detail::float_to_vax_f(v, b);
    return std::string(reinterpret_cast<char*>(b), 4);
  };
  auto decode = [](const std::string& s) { return c3d_detail::vax_f_to_float(reinterpret_cast<const uint8_t*>(s.data())); };
  EXPECT_EQ(encode(1.0f), std::string("\x80\x40\x00\x00", 4));
  EXPECT_EQ(encode(-1.0f), std::string("\x80\xC0\x00\x00", 4));
  EXPECT_EQ(encode(0.5f), std::string("\x00\x40\x00\x00", 4));
  EXPECT_EQ(encode(100.0f), std::string("\xC8\x43\x00\x00", 4));
  EXPECT_EQ(encode(0.0f), std::string(4, '\0'));
  EXPECT_EQ(decode(std::string("\xC8\x43\x00\x00", 4)), 100.0f);
  EXPECT_EQ(decode(std::string("\x00\x00\x12\x34", 4)), 0.0f);     // exponent 0, sign 0: zero
  EXPECT_TRUE(std::isnan(decode(std::string("\x00\x80\x00\x00", 4))));  // the reserved operand
  EXPECT_NEAR(decode(encode(1e38f)), 1e38f, 1e32f);
  EXPECT_NEAR(decode(encode(3e38f)), 1.7e38f, 0.01e38f);  // saturated at the VAX maximum
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> mantissa(-1, 1);
  std::uniform_int_distribution<int> exponent(-100, 100);  // within the VAX range (2^-128 .. 2^127)
  for (int i = 0; i < 2000; ++i) {
    const float v = std::ldexp(mantissa(rng), exponent(rng));
    ASSERT_EQ(decode(encode(v)), v) << v;
  }
}

// --- corruption: every trial reads or throws sh::Error naming the file -----------------------

// True when the file was read (with consistent shapes), false when it threw sh::Error naming it.
bool reads_or_names_file(const std::filesystem::path& path, bool read_analog, bool must_fail, const std::string& trial) {
  return test::reads_or_names_file(path, trial, [&](const std::filesystem::path& p) {
    const C3dFile f = read_c3d(p, C3dOptions{read_analog});
    EXPECT_FALSE(must_fail) << trial << ": read a damaged file";
    EXPECT_EQ(f.points.positions.cols(), 3 * f.points.num_markers()) << trial;
    EXPECT_EQ(f.residuals.rows(), f.points.num_frames()) << trial;
  });
}

TEST(C3dCorruption, TruncatedRealFileAlwaysThrows) {
  SH_REQUIRE_SHARED(path, "mocap/markers_analogs.c3d");
  const std::string raw = test::read_bytes(path);
  const auto dir = sh::testing::temp_dir("c3d_truncated");
  const auto cut = dir / "cut.c3d";
  std::vector<std::size_t> offsets{0, 1, 2, 100, 511, 512, 513, 515, 516, 600, 1024, 4000, 8000, 12000, 14000, 14335, 14336};
  for (int k = 1; k <= 13; ++k) offsets.push_back(14336 + (raw.size() - 14336) * k / 14);  // through the frames
  for (std::size_t offset : offsets) {
    test::write_bytes(cut, raw.substr(0, offset));
    reads_or_names_file(cut, true, true, "cut at " + std::to_string(offset));
  }
}

TEST(C3dCorruption, RandomByteFlipsReadOrThrow) {
  const auto dir = sh::testing::temp_dir("c3d_flips");
  const auto file = dir / "flipped.c3d";
  std::mt19937 rng(2024);
  std::vector<std::pair<std::string, std::string>> sources{{"hand-built", HandBuilt().bytes()}};
  const std::filesystem::path real = sh::testing::shared_data("mocap/markers_analogs.c3d");
  if (!real.empty()) sources.emplace_back("markers_analogs.c3d", test::read_bytes(real));
  for (const auto& [name, good] : sources) {
    int read = 0;
    for (int trial = 0; trial < 200; ++trial) {
      std::string bytes = good;
      // Most flips land in the header and parameters, where a byte changes the meaning of the rest.
      const std::size_t region = trial % 4 == 0 ? bytes.size() : std::min<std::size_t>(bytes.size(), 16384);
      const int flips = 1 + static_cast<int>(rng() % 8);
      for (int k = 0; k < flips; ++k) bytes[rng() % region] = static_cast<char>(rng() & 0xFF);
      test::write_bytes(file, bytes);
      read += reads_or_names_file(file, trial % 2 == 0, false, name + " trial " + std::to_string(trial)) ? 1 : 0;
    }
    // Both outcomes happen: flips in names, descriptions and coordinates are harmless.
    EXPECT_GT(read, 10) << name;
    EXPECT_LT(read, 200) << name;
    std::cout << name << ": " << read << " of 200 damaged files read, the others threw sh::Error\n";
  }
}

}  // namespace
}  // namespace sh::io
