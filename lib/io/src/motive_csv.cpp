// Motive CSV reading: the header rows say what each column is; the data rows are checked cell by
// cell (every non-empty cell must be a finite number) before any column is interpreted.
#include "sh/io/motive_csv.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>

#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::io {
namespace {

struct Line {
  int number = 0;  // 1-based
  std::vector<std::string> cells;
  bool blank() const {
    return std::all_of(cells.begin(), cells.end(), [](const std::string& c) { return c.empty(); });
  }
};

std::string trimmed(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

// Cell text as it may appear in a message: a corrupt file can put any bytes there.
std::string shown(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 40)) out += (c >= 0x20 && c < 0x7F) ? c : '?';
  return s.size() > 40 ? out + "..." : out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

class Parser {
 public:
  explicit Parser(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(int line, const std::string& problem) const {
    throw Error(where_, "line " + std::to_string(line) + ": " + problem);
  }
  [[noreturn]] void fail(int line, int column, const std::string& problem) const {
    throw Error(where_, "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + problem);
  }

  std::vector<Line> split(std::string_view text) const {
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
    std::vector<Line> lines;
    int number = 0;
    while (!text.empty()) {
      const std::size_t end = std::min(text.find('\n'), text.size());
      std::string_view raw = text.substr(0, end);
      text.remove_prefix(std::min(end + 1, text.size()));
      if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
      lines.push_back({++number, cells(raw, number)});
    }
    return lines;
  }

  // A finite number, or NaN for an empty cell.
  double number(const std::string& cell, int line, int column, const std::string& what) const {
    if (cell.empty()) return std::numeric_limits<double>::quiet_NaN();
    double v = 0;
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (ec != std::errc() || end != cell.data() + cell.size() || !std::isfinite(v)) {
      fail(line, column, shown(what) + ": '" + shown(cell) + "' is not a number");
    }
    return v;
  }

 private:
  std::vector<std::string> cells(std::string_view raw, int line) const {
    std::vector<std::string> out;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const char c = raw[i];
      if (quoted) {
        if (c == '"' && i + 1 < raw.size() && raw[i + 1] == '"') {
          cell += '"';
          ++i;
        } else if (c == '"') {
          quoted = false;
        } else {
          cell += c;
        }
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        out.push_back(trimmed(cell));
        cell.clear();
      } else {
        cell += c;
      }
    }
    if (quoted) fail(line, "a quoted cell is not closed");
    out.push_back(trimmed(cell));
    return out;
  }

  std::string where_;
};

struct ColumnGroup {
  std::string type, name, id;
  std::map<std::string, std::map<char, int>> axes;  // kind ("rotation", "position") -> axis -> column
  std::optional<int> mean_marker_error;
};

bool is_marker_type(const std::string& t) { return t == "marker" || t == "rigid body marker" || t == "bone marker"; }
bool is_body_type(const std::string& t) { return t == "rigid body" || t == "bone"; }

}  // namespace

MotiveCsv read_motive_csv(const std::filesystem::path& path) {
  const Parser parser(path.string());
  const std::vector<Line> lines = parser.split(read_file(path));
  if (lines.empty() || lines[0].cells.empty() || lines[0].cells[0] != "Format Version") {
    parser.fail(1, "not a Motive CSV export (the first cell is not 'Format Version')");
  }

  MotiveCsv out;
  const std::vector<std::string>& meta = lines[0].cells;
  std::map<std::string, int> value_column;  // 1-based, for messages
  for (std::size_t k = 0; k < meta.size(); k += 2) {
    if (meta[k].empty() || out.metadata.count(meta[k])) continue;
    out.metadata[meta[k]] = k + 1 < meta.size() ? meta[k + 1] : std::string();
    value_column[meta[k]] = static_cast<int>(k) + 2;
  }
  auto meta_value = [&](const std::string& key) -> std::optional<std::string> {
    const auto it = out.metadata.find(key);
    return it == out.metadata.end() ? std::nullopt : std::optional<std::string>(it->second);
  };
  auto meta_rate = [&](const std::string& key) {
    const std::optional<std::string> v = meta_value(key);
    if (!v) return 0.0;
    const double rate = parser.number(*v, 1, value_column[key], key);
    if (!(rate > 0)) parser.fail(1, value_column[key], key + " '" + shown(*v) + "' is not a positive number");
    return rate;
  };
  out.format_version = meta_value("Format Version").value_or("");
  out.capture_rate_hz = meta_rate("Capture Frame Rate");
  out.export_rate_hz = meta_rate("Export Frame Rate");
  out.rotation_type = meta_value("Rotation Type").value_or("Quaternion");
  out.length_units = meta_value("Length Units").value_or("Meters");
  out.coordinate_space = meta_value("Coordinate Space").value_or("");

  const std::string rotation = lower(out.rotation_type);
  const bool quaternion = rotation == "quaternion";
  const std::vector<std::string> euler_orders{"xyz", "xzy", "yxz", "yzx", "zxy", "zyx"};
  if (!quaternion && std::find(euler_orders.begin(), euler_orders.end(), rotation) == euler_orders.end()) {
    parser.fail(1, "unknown Rotation Type '" + shown(out.rotation_type) + "' (Quaternion or an Euler order such as XYZ)");
  }
  const std::string units = lower(out.length_units);
  double to_metres = 1.0;
  if (units == "meters") {
    out.markers.source_units = "m";
  } else if (units == "centimeters") {
    out.markers.source_units = "cm";
    to_metres = 0.01;
  } else if (units == "millimeters") {
    out.markers.source_units = "mm";
    to_metres = 0.001;
  } else {
    parser.fail(1, "unknown Length Units '" + shown(out.length_units) + "' (Meters, Centimeters or Millimeters)");
  }
  out.markers.rate_hz = out.export_rate_hz > 0 ? out.export_rate_hz : out.capture_rate_hz;
  if (out.markers.rate_hz == 0) parser.fail(1, "neither Export Frame Rate nor Capture Frame Rate is given");
  out.markers.up_axis = 'y';

  // --- header rows ---------------------------------------------------------------------------
  std::size_t next = 1;
  auto next_row = [&](const std::string& wanted) -> const Line& {
    while (next < lines.size() && lines[next].blank()) ++next;
    if (next == lines.size()) parser.fail(lines.back().number, "the file ends before the " + wanted + " row");
    return lines[next];
  };
  auto labelled_row = [&](const std::string& label, bool optional) -> const Line* {
    while (next < lines.size() && lines[next].blank()) ++next;
    if (optional && next == lines.size()) return nullptr;  // the next required row reports the end
    const Line& row = next_row("'" + label + "'");
    if (row.cells.size() >= 2 && row.cells[0].empty() && lower(row.cells[1]) == lower(label)) {
      ++next;
      return &row;
    }
    if (!optional) parser.fail(row.number, "expected the '" + label + "' header row");
    return nullptr;
  };
  const Line& type_row = *labelled_row("Type", false);
  const Line& name_row = *labelled_row("Name", false);
  const Line& id_row = *labelled_row("ID", false);
  labelled_row("Parent", true);
  const Line& kind_row = next_row("data-kind (Rotation / Position)");
  if (kind_row.cells.size() < 2 || !kind_row.cells[0].empty() || !kind_row.cells[1].empty()) {
    parser.fail(kind_row.number, "expected the data-kind row (Rotation / Position ...), which starts with two empty cells");
  }
  ++next;
  const Line& axis_row = next_row("axis (Frame, Time ...)");
  if (axis_row.cells.size() < 2 || lower(axis_row.cells[0]) != "frame" || lower(axis_row.cells[1]).rfind("time", 0) != 0) {
    parser.fail(axis_row.number, "expected the axis row 'Frame,Time (Seconds),...'");
  }
  ++next;
  // The widest header row sets the column count (a Mean Marker Error column has no axis cell,
  // so the axis row may end in empty cells); header rows are padded to it.
  std::size_t width = 2;
  std::vector<std::vector<std::string>> header{type_row.cells, name_row.cells, id_row.cells, kind_row.cells, axis_row.cells};
  for (const auto& cells : header) {
    std::size_t used = cells.size();
    while (used > 2 && cells[used - 1].empty()) --used;
    width = std::max(width, used);
  }
  for (auto& cells : header) cells.resize(std::max(cells.size(), width));
  const std::vector<std::string>& types = header[0];
  const std::vector<std::string>& names = header[1];
  const std::vector<std::string>& ids = header[2];
  const std::vector<std::string>& kinds = header[3];
  const std::vector<std::string>& axes = header[4];

  // A data row has at least `width` cells; any beyond must be empty.
  auto check_width = [&](const Line& row) {
    if (row.cells.size() < width) {
      parser.fail(row.number, std::to_string(row.cells.size()) + " cells, but the header rows have " + std::to_string(width));
    }
    for (std::size_t c = width; c < row.cells.size(); ++c) {
      if (!row.cells[c].empty()) {
        parser.fail(row.number, static_cast<int>(c + 1), "a cell beyond the " + std::to_string(width) + " columns of the header rows");
      }
    }
  };

  std::vector<ColumnGroup> groups;
  std::vector<std::string> column_names(width);
  column_names[0] = "Frame";
  column_names[1] = "Time";
  for (std::size_t c = 2; c < width; ++c) {
    const std::string type = lower(types[c]);
    const std::string& name = names[c];
    const std::string& id = ids[c];
    const std::string kind = lower(kinds[c]);
    const std::string& axis_text = axes[c];
    column_names[c] = name + " " + kinds[c] + (axis_text.empty() ? "" : " " + axis_text);
    if (type.empty()) continue;
    auto g = std::find_if(groups.begin(), groups.end(),
                          [&](const ColumnGroup& x) { return lower(x.type) == type && x.name == name && x.id == id; });
    if (g == groups.end()) g = groups.insert(groups.end(), ColumnGroup{types[c], name, id, {}, std::nullopt});
    const int column = static_cast<int>(c);
    if (kind == "mean marker error") {
      g->mean_marker_error = column;
    } else if (kind == "rotation" || kind == "position") {
      const std::string a = lower(axis_text);
      if (a.size() != 1 || std::string("xyzw").find(a[0]) == std::string::npos || (kind == "position" && a[0] == 'w')) {
        parser.fail(axis_row.number, column + 1, "unexpected axis '" + shown(axis_text) + "' for " + shown(name + " " + kinds[c]));
      }
      if (!g->axes[kind].emplace(a[0], column).second) {
        parser.fail(axis_row.number, column + 1, "a second " + shown(axis_text) + " column for " + shown(name + " " + kinds[c]));
      }
    }
  }

  // --- data rows ------------------------------------------------------------------------------
  std::vector<double> values;
  std::vector<int> row_lines;
  for (; next < lines.size(); ++next) {
    const Line& row = lines[next];
    if (row.blank()) continue;
    check_width(row);
    for (std::size_t c = 0; c < width; ++c) {
      const int column = static_cast<int>(c) + 1;
      const double v = parser.number(row.cells[c], row.number, column, column_names[c]);
      if (c < 2 && std::isnan(v)) parser.fail(row.number, column, shown(column_names[c]) + " is empty");
      values.push_back(v);
    }
    row_lines.push_back(row.number);
  }
  const auto frames = static_cast<Eigen::Index>(row_lines.size());
  auto cell = [&](Eigen::Index t, int column) { return values[static_cast<std::size_t>(t) * width + static_cast<std::size_t>(column)]; };

  out.time_s.resize(frames);
  for (Eigen::Index t = 0; t < frames; ++t) out.time_s(t) = cell(t, 1);
  if (frames > 0) {
    const double first = cell(0, 0);
    if (std::fabs(first) > 2e9 || first != std::floor(first)) parser.fail(row_lines[0], 1, "the frame number is not an integer");
    out.markers.first_frame = static_cast<int>(first);
  }

  // Columns of `kind` in the order of `order`, or an error naming what is missing.
  auto columns = [&](const ColumnGroup& g, const std::string& kind, const std::string& order) {
    std::vector<int> cols;
    const auto& present = g.axes.at(kind);
    for (char a : order) {
      const auto it = present.find(a);
      if (it == present.end()) {
        parser.fail(axis_row.number, shown(g.name + " (" + g.type + ")") + " has no " + kind + " " +
                                         std::string(1, static_cast<char>(std::toupper(static_cast<unsigned char>(a)))) + " column");
      }
      cols.push_back(it->second);
    }
    return cols;
  };
  auto gather = [&](const std::vector<int>& cols, double factor) {
    motion::RowMatrixXd m(frames, static_cast<Eigen::Index>(cols.size()));
    for (Eigen::Index t = 0; t < frames; ++t) {
      for (std::size_t k = 0; k < cols.size(); ++k) m(t, static_cast<Eigen::Index>(k)) = cell(t, cols[k]) * factor;
    }
    return m;
  };

  std::vector<motion::RowMatrixXd> marker_columns;
  for (const ColumnGroup& g : groups) {
    const std::string type = lower(g.type);
    const bool has_position = g.axes.count("position") != 0;
    if (is_marker_type(type) && has_position) {
      marker_columns.push_back(gather(columns(g, "position", "xyz"), to_metres));
      out.markers.labels.push_back(g.name);
      out.markers.descriptions.push_back(g.type);
    } else if (is_body_type(type)) {
      MotiveRigidBody body;
      body.name = g.name;
      body.type = g.type;
      body.rotation.resize(frames, 0);
      body.position.resize(frames, 0);
      if (g.axes.count("rotation")) body.rotation = gather(columns(g, "rotation", quaternion ? "wxyz" : "xyz"), 1.0);
      if (has_position) body.position = gather(columns(g, "position", "xyz"), to_metres);
      if (g.mean_marker_error) body.mean_marker_error = gather({*g.mean_marker_error}, to_metres).col(0);
      out.rigid_bodies.push_back(std::move(body));
    }
  }
  out.markers.positions.resize(frames, 3 * static_cast<Eigen::Index>(marker_columns.size()));
  for (std::size_t m = 0; m < marker_columns.size(); ++m) {
    out.markers.positions.middleCols(3 * static_cast<Eigen::Index>(m), 3) = marker_columns[m];
  }
  // A marker is either seen or not: a partly empty sample is a gap in all three coordinates.
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (int m = 0; m < out.markers.num_markers(); ++m) {
      if (out.markers.at(static_cast<int>(t), m).array().isNaN().any()) out.markers.clear(static_cast<int>(t), m);
    }
  }
  return out;
}

}  // namespace sh::io
