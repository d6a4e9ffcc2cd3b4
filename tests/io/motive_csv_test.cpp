// Motive CSV reading, on CSVs the test writes in the format 1.23 layout (no real skeleton export
// is in the shared data): every column type, gaps, units, rotation types, the optional Parent
// row, CRLF and BOM, every error, and truncated or corrupted variants.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <random>
#include <sstream>

#include "io_test_util.h"
#include "sh/io/motive_csv.h"

namespace sh::io {
namespace {

struct CsvOptions {
  std::string units = "Meters";
  double unit_per_metre = 1.0;
  std::string rotation = "Quaternion";
  bool parent_row = true;
  bool crlf = false;
  bool bom = false;
  int frames = 6;
};

// The value written for column `c` at frame `t` (metres or quaternion/degree units); gaps are
// written as empty cells.
double value(int t, int c) { return 0.1 * c + 0.01 * t; }
bool is_gap(int t, int c) { return (t == 2 && c >= 9 && c <= 11) || (t == 4 && c >= 2 && c <= 10); }

// Columns (from 2): Body1 rigid body rotation (4 or 3) + position + mean marker error, its
// rigid body marker (position + quality), an unlabeled marker, a bone (rotation + position),
// a bone marker.
std::string motive_csv(const CsvOptions& o) {
  const bool quat = o.rotation == "Quaternion";
  std::vector<std::string> types, names, ids, parents, kinds, axes;
  auto add = [&](const std::string& type, const std::string& name, const std::string& id, const std::string& kind,
                 const std::string& axis_list) {
    for (char a : axis_list) {
      types.push_back(type);
      names.push_back(name);
      ids.push_back(id);
      parents.push_back(type == "Bone" ? "Skel" : "");
      kinds.push_back(kind);
      axes.push_back(a == '-' ? "" : std::string(1, a));
    }
  };
  add("Rigid Body", "Body1", "1", "Rotation", quat ? "XYZW" : "XYZ");
  add("Rigid Body", "Body1", "1", "Position", "XYZ");
  add("Rigid Body", "Body1", "1", "Mean Marker Error", "-");
  add("Rigid Body Marker", "Body1:Marker1", "1-1", "Position", "XYZ");
  add("Rigid Body Marker", "Body1:Marker1", "1-1", "Marker Quality", "-");
  add("Marker", "Unlabeled 1000", "\"Marker 1000\"", "Position", "XYZ");
  add("Bone", "Skel:Hip", "2", "Rotation", quat ? "XYZW" : "XYZ");
  add("Bone", "Skel:Hip", "2", "Position", "XYZ");
  add("Bone Marker", "Skel:WaistLFront", "2-1", "Position", "XYZ");
  const std::string eol = o.crlf ? "\r\n" : "\n";
  auto row = [&](const std::string& a, const std::string& b, const std::vector<std::string>& cells) {
    std::string r = a + "," + b;
    for (const std::string& c : cells) r += "," + c;
    return r + eol;
  };
  std::ostringstream s;
  if (o.bom) s << "\xEF\xBB\xBF";
  s << "Format Version,1.23,Take Name,Take 2024-01-01 10.00.00 AM,Take Notes,\"notes, with a comma\",Capture Frame Rate,"
       "120.000000,Export Frame Rate,60.000000,Capture Start Time,2024-01-01 10.00.00.000 AM,Total Frames in Take,"
    << o.frames << ",Total Exported Frames," << o.frames << ",Rotation Type," << o.rotation << ",Length Units," << o.units
    << ",Coordinate Space,Global" << eol << eol;
  s << row("", "Type", types) << row("", "Name", names) << row("", "ID", ids);
  if (o.parent_row) s << row("", "Parent", parents);
  s << row("", "", kinds) << row("Frame", "Time (Seconds)", axes);
  for (int t = 0; t < o.frames; ++t) {
    std::vector<std::string> cells;
    for (std::size_t i = 0; i < types.size(); ++i) {
      const int c = static_cast<int>(i) + 2;
      const bool length = kinds[i] == "Position" || kinds[i] == "Mean Marker Error";
      std::ostringstream v;
      v.precision(12);
      v << value(t, c) * (length ? o.unit_per_metre : 1.0);
      cells.push_back(is_gap(t, c) ? "" : v.str());
    }
    s << row(std::to_string(100 + t), std::to_string(t / 60.0), cells);
  }
  return s.str();
}

MotiveCsv read_text(const std::string& name, const std::string& text) {
  const auto path = sh::testing::temp_dir("motive_" + name) / (name + ".csv");
  test::write_bytes(path, text);
  return read_motive_csv(path);
}

void expect_layout(const MotiveCsv& f, const CsvOptions& o) {
  const bool quat = o.rotation == "Quaternion";
  const int rot = quat ? 4 : 3;
  EXPECT_EQ(f.format_version, "1.23");
  EXPECT_EQ(f.capture_rate_hz, 120.0);
  EXPECT_EQ(f.export_rate_hz, 60.0);
  EXPECT_EQ(f.rotation_type, o.rotation);
  EXPECT_EQ(f.length_units, o.units);
  EXPECT_EQ(f.coordinate_space, "Global");
  EXPECT_EQ(f.metadata.at("Take Notes"), "notes, with a comma");
  ASSERT_EQ(f.time_s.size(), o.frames);
  EXPECT_NEAR(f.time_s(o.frames - 1), (o.frames - 1) / 60.0, 1e-6);

  const MarkerTrajectories& m = f.markers;
  EXPECT_EQ(m.labels, (std::vector<std::string>{"Body1:Marker1", "Unlabeled 1000", "Skel:WaistLFront"}));
  EXPECT_EQ(m.descriptions, (std::vector<std::string>{"Rigid Body Marker", "Marker", "Bone Marker"}));
  EXPECT_EQ(m.rate_hz, 60.0);
  EXPECT_EQ(m.first_frame, 100);
  EXPECT_EQ(m.up_axis, 'y');
  ASSERT_EQ(m.num_frames(), o.frames);
  const int first_column[3] = {2 + rot + 4, 2 + rot + 4 + 4, 2 + rot + 4 + 4 + 3 + rot + 3};
  for (int t = 0; t < o.frames; ++t) {
    for (int k = 0; k < 3; ++k) {
      const int c = first_column[k];
      SCOPED_TRACE("frame " + std::to_string(t) + " marker " + std::to_string(k));
      const bool gap = is_gap(t, c) || is_gap(t, c + 1) || is_gap(t, c + 2);
      ASSERT_EQ(m.valid(t, k), !gap);
      if (!gap) {
        EXPECT_LT((m.at(t, k) - Eigen::Vector3d(value(t, c), value(t, c + 1), value(t, c + 2))).norm(), 1e-9);
      }
    }
  }

  ASSERT_EQ(f.rigid_bodies.size(), 2u);
  const MotiveRigidBody& body = f.rigid_bodies[0];
  EXPECT_EQ(body.name, "Body1");
  EXPECT_EQ(body.type, "Rigid Body");
  ASSERT_EQ(body.rotation.cols(), rot);
  ASSERT_EQ(body.position.cols(), 3);
  ASSERT_EQ(body.mean_marker_error.size(), o.frames);
  auto expect_cell = [](double actual, int t, int c) {
    if (is_gap(t, c)) {
      EXPECT_TRUE(std::isnan(actual)) << "frame " << t << " column " << c;
    }
    else EXPECT_NEAR(actual, value(t, c), 1e-9) << "frame " << t << " column " << c;
  };
  for (int t = 0; t < o.frames; ++t) {
    if (quat) {  // the file's X,Y,Z,W at columns 2..5, stored w,x,y,z
      expect_cell(body.rotation(t, 0), t, 5);
      expect_cell(body.rotation(t, 1), t, 2);
    } else {
      expect_cell(body.rotation(t, 2), t, 4);  // degrees as written
    }
    expect_cell(body.mean_marker_error(t), t, 2 + rot + 3);
  }
  EXPECT_TRUE(std::isnan(body.position(4, 0)));  // an empty cell
  EXPECT_NEAR(body.position(3, 1), value(3, 2 + rot + 1), 1e-9);
  const MotiveRigidBody& bone = f.rigid_bodies[1];
  EXPECT_EQ(bone.name, "Skel:Hip");
  EXPECT_EQ(bone.type, "Bone");
  EXPECT_EQ(bone.rotation.cols(), rot);
  EXPECT_EQ(bone.mean_marker_error.size(), 0);
  EXPECT_NEAR(bone.position(1, 2), value(1, first_column[1] + 3 + rot + 2), 1e-9);
}

TEST(MotiveCsv, ReadsEveryColumnTypeWithGaps) {
  const CsvOptions o;
  expect_layout(read_text("basic", motive_csv(o)), o);
}

TEST(MotiveCsv, ConvertsCentimetresAndMillimetres) {
  CsvOptions cm;
  cm.units = "Centimeters";
  cm.unit_per_metre = 100;
  const MotiveCsv a = read_text("cm", motive_csv(cm));
  expect_layout(a, cm);
  EXPECT_EQ(a.markers.source_units, "cm");
  CsvOptions mm;
  mm.units = "Millimeters";
  mm.unit_per_metre = 1000;
  const MotiveCsv b = read_text("mm", motive_csv(mm));
  expect_layout(b, mm);
  EXPECT_EQ(b.markers.source_units, "mm");
}

TEST(MotiveCsv, EulerRotationTypeKeepsDegrees) {
  CsvOptions o;
  o.rotation = "XYZ";
  expect_layout(read_text("euler", motive_csv(o)), o);
}

TEST(MotiveCsv, ParentRowOptionalAndCrlfBomAccepted) {
  CsvOptions o;
  o.parent_row = false;
  expect_layout(read_text("no_parent", motive_csv(o)), o);
  o.parent_row = true;
  o.crlf = true;
  o.bom = true;
  expect_layout(read_text("crlf_bom", motive_csv(o)), o);
}

TEST(MotiveCsv, ToleratesTrailingEmptyCells) {
  std::string text = motive_csv({});
  // An extra empty cell at the end of every data row and of the axis row.
  std::string out;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) out += line + (line.rfind("Frame", 0) == 0 || std::isdigit(static_cast<unsigned char>(line[0])) ? ",,\n" : "\n");
  expect_layout(read_text("trailing", out), CsvOptions{});
}

// Replaces the first occurrence of `from` at or after `after` with `to`.
std::string replaced(std::string s, const std::string& from, const std::string& to, const std::string& after = "") {
  const std::size_t start = after.empty() ? 0 : s.find(after);
  const std::size_t at = s.find(from, start);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

TEST(MotiveCsv, ErrorsNameFileLineAndColumn) {
  const auto path = sh::testing::temp_dir("motive_errors") / "bad.csv";
  const std::string good = motive_csv({});
  auto expect_error = [&](const std::string& text, std::vector<std::string> parts) {
    test::write_bytes(path, text);
    bool thrown = false;
    try {
      read_motive_csv(path);
    } catch (const Error& e) {
      thrown = true;
      parts.push_back(path.string());
      for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
    }
    EXPECT_TRUE(thrown) << parts.front();
  };
  expect_error("hello,world\n1,2\n", {"line 1", "not a Motive CSV"});
  expect_error(replaced(good, ",Name,", ",Nom,"), {"line 4", "'Name' header row"});
  expect_error(replaced(good, ",ID,", ",Parent,"), {"line 5", "'ID' header row"});
  expect_error(good.substr(0, good.find("Frame,Time")), {"ends before the axis"});
  expect_error(replaced(good, "Meters", "Inches"), {"line 1", "unknown Length Units 'Inches'"});
  expect_error(replaced(good, "Quaternion", "Matrix"), {"line 1", "unknown Rotation Type 'Matrix'"});
  expect_error(replaced(good, "60.000000", "fast"), {"line 1, column 10", "Export Frame Rate"});
  // Line 9 is the first data row: "100,0.000000,0.2,0.3,0.4,...".
  expect_error(replaced(good, ",0.3,", ",abc,", "\n100,"), {"line 9, column 4", "Body1 Rotation Y", "'abc' is not a number"});
  expect_error(replaced(good, ",0.3,", ",inf,", "\n100,"), {"line 9, column 4", "not a number"});
  expect_error(replaced(good, "\n101,", "\n,"), {"line 10, column 1", "Frame is empty"});
  const std::size_t row11 = good.find("\n101,");
  const std::size_t row11_end = good.find('\n', row11 + 1);
  expect_error(good.substr(0, good.rfind(',', row11_end)) + good.substr(row11_end), {"line 10", "cells, but the header rows have"});
  expect_error(good.substr(0, row11_end) + ",7" + good.substr(row11_end), {"line 10, column", "beyond the"});
  expect_error(replaced(good, "Z,X,Y,Z", "Z,X,Q,Z"), {"line 8", "unexpected axis 'Q'"});
  expect_error(replaced(good, "\"notes", "\"notes\n"), {"line 1", "not closed"});
}

// True when the file was read (with consistent shapes), false when it threw sh::Error naming it.
bool reads_or_names_file(const std::filesystem::path& path, const std::string& trial) {
  return test::reads_or_names_file(path, trial, [&](const std::filesystem::path& p) {
    const MotiveCsv f = read_motive_csv(p);
    EXPECT_EQ(f.markers.positions.cols(), 3 * f.markers.num_markers()) << trial;
    EXPECT_EQ(f.markers.num_frames(), f.time_s.size()) << trial;
  });
}

TEST(MotiveCsv, TruncatedAndCorruptedFilesReadOrThrow) {
  const auto path = sh::testing::temp_dir("motive_corrupt") / "damaged.csv";
  CsvOptions o;
  o.crlf = true;
  const std::string good = motive_csv(o);
  int cuts = 0, threw = 0;
  for (std::size_t cut = 0; cut < good.size(); cut += 13, ++cuts) {
    test::write_bytes(path, good.substr(0, cut));
    threw += reads_or_names_file(path, "cut at " + std::to_string(cut)) ? 0 : 1;
  }
  // Every cut inside the header rows or inside a data row fails; only cuts at a line end read.
  EXPECT_GT(threw, cuts * 3 / 4);
  std::mt19937 rng(99);
  const std::string alphabet = ",\r\n\"-.eE0123456789 xyzXYZ\xEF\xBB\xBF\x01";
  int read = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string bytes = good;
    const int flips = 1 + static_cast<int>(rng() % 6);
    for (int k = 0; k < flips; ++k) {
      const char c = trial % 2 ? static_cast<char>(rng() & 0xFF) : alphabet[rng() % alphabet.size()];
      bytes[rng() % bytes.size()] = c;
    }
    test::write_bytes(path, bytes);
    read += reads_or_names_file(path, "trial " + std::to_string(trial)) ? 1 : 0;
  }
  EXPECT_GT(read, 5);  // flips inside names and digits of numbers still read
  EXPECT_LT(read, 295);
}

}  // namespace
}  // namespace sh::io
