// C3D reading. The file is read whole and every access goes through FileView, which checks the
// offset against the file size, so a corrupt count or offset becomes an sh::Error, never a read
// out of bounds. Counts are checked against the bytes they need before anything is allocated.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/c3d.h"

namespace sh::io {

namespace c3d_detail {

float vax_f_to_float(const uint8_t b[4]) {
  const uint32_t high = static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8);
  const uint32_t low = static_cast<uint32_t>(b[2]) | (static_cast<uint32_t>(b[3]) << 8);
  const bool negative = (high & 0x8000u) != 0;
  const int exponent = static_cast<int>((high >> 7) & 0xFFu);
  const uint32_t fraction = ((high & 0x7Fu) << 16) | low;
  if (exponent == 0) return negative ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  // The 24-bit mantissa 0.1fff... read as an integer is scaled by 2^-24.
  const double magnitude = std::ldexp(static_cast<double>(0x800000u | fraction), exponent - 128 - 24);
  return static_cast<float>(negative ? -magnitude : magnitude);
}

}  // namespace c3d_detail

namespace {

enum class Processor { kIntel = 84, kDec = 85, kMips = 86 };

std::string at_byte(std::size_t offset) { return " at byte " + std::to_string(offset); }

class FileView {
 public:
  FileView(const std::string& bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}

  std::size_t size() const { return bytes_.size(); }
  const std::string& where() const { return where_; }
  void set_processor(Processor p) { processor_ = p; }
  Processor processor() const { return processor_; }

  [[noreturn]] void fail(const std::string& problem) const { throw Error(where_, problem); }
  void need(std::size_t offset, std::size_t count, const std::string& what) const {
    if (offset > size() || count > size() - offset) {
      fail("truncated " + what + ": needs " + std::to_string(count) + " bytes" + at_byte(offset) +
           ", the file has " + std::to_string(size()));
    }
  }

  uint8_t u8(std::size_t off) const {
    need(off, 1, "file");
    return static_cast<uint8_t>(bytes_[off]);
  }
  int8_t i8(std::size_t off) const { return static_cast<int8_t>(u8(off)); }
  uint16_t u16(std::size_t off) const {
    need(off, 2, "file");
    const uint16_t a = static_cast<uint8_t>(bytes_[off]), b = static_cast<uint8_t>(bytes_[off + 1]);
    return processor_ == Processor::kMips ? static_cast<uint16_t>((a << 8) | b) : static_cast<uint16_t>(a | (b << 8));
  }
  int16_t i16(std::size_t off) const { return static_cast<int16_t>(u16(off)); }
  float f32(std::size_t off) const {
    need(off, 4, "file");
    uint8_t b[4];
    std::memcpy(b, bytes_.data() + off, 4);
    if (processor_ == Processor::kDec) return c3d_detail::vax_f_to_float(b);
    uint32_t bits = 0;
    for (int k = 0; k < 4; ++k) {
      const int shift = processor_ == Processor::kMips ? 8 * (3 - k) : 8 * k;
      bits |= static_cast<uint32_t>(b[k]) << shift;
    }
    float value;
    std::memcpy(&value, &bits, 4);
    return value;
  }
  std::string text(std::size_t off, std::size_t count) const {
    need(off, count, "file");
    return bytes_.substr(off, count);
  }

 private:
  const std::string& bytes_;
  std::string where_;
  Processor processor_ = Processor::kIntel;
};

std::string trimmed(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (std::isspace(static_cast<unsigned char>(s[b])) || s[b] == '\0')) ++b;
  while (e > b && (std::isspace(static_cast<unsigned char>(s[e - 1])) || s[e - 1] == '\0')) --e;
  return s.substr(b, e - b);
}

// Names and values as they may appear in a message: a corrupt file can put any bytes there.
std::string shown(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 40)) out += (c >= 0x20 && c < 0x7F) ? c : '?';
  return s.size() > 40 ? out + "..." : out;
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

struct Parameter {
  std::string key;  // "GROUP:NAME", upper case
  int type = 0;     // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::size_t data_offset = 0;
  std::size_t count = 1;  // elements: product of dims (1 for a scalar)
};

class Parameters {
 public:
  Parameters(const FileView& file, std::size_t begin, std::size_t end) : file_(file) { parse(begin, end); }

  const Parameter* find(const std::string& key) const {
    const auto it = params_.find(key);
    return it == params_.end() ? nullptr : &it->second;
  }

  std::vector<std::string> strings(const Parameter& p) const {
    if (p.type != -1) file_.fail("parameter " + shown(p.key) + " is not a character parameter");
    const std::size_t length = p.dims.empty() ? 1 : static_cast<std::size_t>(p.dims[0]);
    const std::size_t n = length == 0 ? 0 : p.count / length;
    std::vector<std::string> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(trimmed(file_.text(p.data_offset + i * length, length)));
    return out;
  }

  // Numbers of any numeric type; int16 counts above 32767 are read unsigned when `unsigned16`.
  std::vector<double> numbers(const Parameter& p, bool unsigned16 = false) const {
    std::vector<double> out;
    out.reserve(p.count);
    for (std::size_t i = 0; i < p.count; ++i) {
      if (p.type == 1) out.push_back(file_.u8(p.data_offset + i));
      else if (p.type == 2 && unsigned16) out.push_back(file_.u16(p.data_offset + 2 * i));
      else if (p.type == 2) out.push_back(file_.i16(p.data_offset + 2 * i));
      else if (p.type == 4) out.push_back(file_.f32(p.data_offset + 4 * i));
      else file_.fail("parameter " + shown(p.key) + " is not numeric");
    }
    for (double v : out) {
      if (!std::isfinite(v)) file_.fail("parameter " + shown(p.key) + " holds a NaN or infinite value");
    }
    return out;
  }

  std::optional<double> number(const std::string& key, bool unsigned16 = false) const {
    const Parameter* p = find(key);
    if (!p) return std::nullopt;
    const std::vector<double> v = numbers(*p, unsigned16);
    if (v.empty()) file_.fail("parameter " + shown(key) + " is empty");
    return v[0];
  }

  // A count (USED, FRAMES, DATA_START): a non-negative integer, int16 read unsigned.
  std::optional<int64_t> count(const std::string& key) const {
    const std::optional<double> v = number(key, true);
    if (!v) return std::nullopt;
    if (*v < 0 || *v > 2147483647.0 || *v != std::floor(*v)) {
      file_.fail("parameter " + shown(key) + " is not a valid count (" + std::to_string(*v) + ")");
    }
    return static_cast<int64_t>(*v);
  }

  // KEY, KEY2, KEY3, ... concatenated (LABELS2 holds labels 256 onwards).
  std::vector<std::string> string_series(const std::string& key) const {
    std::vector<std::string> out;
    for (int k = 1;; ++k) {
      const Parameter* p = find(k == 1 ? key : key + std::to_string(k));
      if (!p) break;
      for (std::string& s : strings(*p)) out.push_back(std::move(s));
    }
    return out;
  }
  std::vector<double> number_series(const std::string& key, bool unsigned16 = false) const {
    std::vector<double> out;
    for (int k = 1;; ++k) {
      const Parameter* p = find(k == 1 ? key : key + std::to_string(k));
      if (!p) break;
      for (double v : numbers(*p, unsigned16)) out.push_back(v);
    }
    return out;
  }

 private:
  // Records: name length (negative = locked), id (negative = group), name, offset to the next
  // record from the offset field itself (0 = last), then for a parameter: type, dims, data,
  // description. Groups and parameters may come in any order, so names resolve afterwards.
  void parse(std::size_t begin, std::size_t end) {
    std::map<int, std::string> groups;
    std::vector<std::pair<int, Parameter>> pending;
    std::size_t pos = begin;
    auto inside = [&](std::size_t off, std::size_t n, std::size_t record) {
      if (off > end || n > end - off) {
        file_.fail("parameter record" + at_byte(record) + " runs past the end of the parameter section" +
                   at_byte(end));
      }
    };
    while (pos < end) {
      const int name_length = std::abs(static_cast<int>(file_.i8(pos)));
      if (name_length == 0) break;
      inside(pos, 2, pos);
      const int id = file_.i8(pos + 1);
      inside(pos + 2, static_cast<std::size_t>(name_length) + 2, pos);
      const std::string name = upper(trimmed(file_.text(pos + 2, static_cast<std::size_t>(name_length))));
      const std::size_t offset_field = pos + 2 + static_cast<std::size_t>(name_length);
      const uint16_t to_next = file_.u16(offset_field);
      std::size_t cur = offset_field + 2;
      if (id < 0) {
        inside(cur, 1, pos);
        inside(cur + 1, file_.u8(cur), pos);
        groups[-id] = name;
      } else if (id > 0) {
        inside(cur, 2, pos);
        Parameter p;
        p.type = file_.i8(cur);
        const int ndims = file_.u8(cur + 1);
        if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
          file_.fail("parameter " + shown(name) + at_byte(pos) + " has unknown type " + std::to_string(p.type));
        }
        inside(cur + 2, static_cast<std::size_t>(ndims), pos);
        p.data_offset = cur + 2 + static_cast<std::size_t>(ndims);
        const std::size_t element = static_cast<std::size_t>(std::abs(p.type));
        // Saturated at one more element than the section holds, so 255 dims cannot overflow;
        // a zero dimension (an empty list) makes the product 0 however large the others are.
        const std::size_t cap = (end - p.data_offset) / element + 1;
        bool empty = false;
        for (int d = 0; d < ndims; ++d) {
          p.dims.push_back(file_.u8(cur + 2 + static_cast<std::size_t>(d)));
          empty = empty || p.dims.back() == 0;
          p.count = std::min(cap, p.count * static_cast<std::size_t>(std::max(1, p.dims.back())));
        }
        if (empty) p.count = 0;
        const std::size_t data_bytes = p.count * element;
        inside(p.data_offset, data_bytes + 1, pos);
        inside(p.data_offset + data_bytes + 1, file_.u8(p.data_offset + data_bytes), pos);
        pending.emplace_back(id, std::move(p));
        pending.back().second.key = name;
      }
      if (to_next == 0) break;
      if (offset_field + to_next > end) {
        file_.fail("parameter record" + at_byte(pos) + " points to a next record" + at_byte(offset_field + to_next) +
                   ", past the end of the parameter section" + at_byte(end));
      }
      pos = offset_field + to_next;
    }
    for (auto& [group_id, p] : pending) {
      const auto g = groups.find(group_id);
      if (g == groups.end()) continue;  // a parameter of no group cannot be asked for
      p.key = g->second + ":" + p.key;
      params_.emplace(p.key, p);  // a repeated name keeps its first record
    }
  }

  const FileView& file_;
  std::map<std::string, Parameter> params_;
};

// "mm", "cm" or "m" (any case; empty = mm) as the canonical name and metres per unit.
std::pair<std::string, double> point_units(const std::string& units, const FileView& file) {
  const std::string u = upper(units);
  if (u.empty() || u == "MM") return {"mm", 0.001};
  if (u == "CM") return {"cm", 0.01};
  if (u == "M") return {"m", 1.0};
  file.fail("POINT:UNITS '" + shown(units) + "' is not mm, cm or m");
}

struct Header {
  int points = 0, analog_per_frame = 0, first_frame = 0, last_frame = 0, max_gap = 0;
  int data_block = 0, analog_samples_per_channel = 0;
  double scale = 0, rate = 0;
};

Header read_header(const FileView& f) {
  Header h;
  h.points = f.u16(2);
  h.analog_per_frame = f.u16(4);
  h.first_frame = f.u16(6);
  h.last_frame = f.u16(8);
  h.max_gap = f.u16(10);
  h.scale = f.f32(12);
  h.data_block = f.u16(16);
  h.analog_samples_per_channel = f.u16(18);
  h.rate = f.f32(20);
  return h;
}

}  // namespace

C3dFile read_c3d(const std::filesystem::path& path, const C3dOptions& options) {
  const std::string bytes = read_file(path);
  FileView f(bytes, path.string());
  if (f.size() < 512) f.fail("truncated header: the file has " + std::to_string(f.size()) + " bytes, a C3D header 512");
  if (f.u8(1) != 0x50) f.fail("not a C3D file: byte 2 is " + std::to_string(f.u8(1)) + ", not the C3D key 80 (0x50)");
  const int parameter_block = f.u8(0);
  if (parameter_block < 2) f.fail("header names parameter block " + std::to_string(parameter_block) + " (must be >= 2)");
  const std::size_t parameter_start = static_cast<std::size_t>(parameter_block - 1) * 512;
  f.need(parameter_start, 4, "parameter section");

  C3dFile out;
  const int processor = f.u8(parameter_start + 3);
  if (processor < 84 || processor > 86) {
    f.fail("unknown processor type " + std::to_string(processor) + at_byte(parameter_start + 3) + " (84 Intel, 85 DEC, 86 MIPS)");
  }
  f.set_processor(static_cast<Processor>(processor));
  out.processor = processor == 84 ? "intel" : processor == 85 ? "dec" : "mips";
  const Header h = read_header(f);
  // Some writers (Kistler, an old DEC file) count more parameter blocks than there are before
  // the data; the data start of header word 9 then ends the section.
  std::size_t parameter_end = parameter_start + static_cast<std::size_t>(f.u8(parameter_start + 2)) * 512;
  const std::size_t header_data_offset = static_cast<std::size_t>(std::max(h.data_block - 1, 0)) * 512;
  if (header_data_offset > parameter_start && (header_data_offset < parameter_end || parameter_end == parameter_start)) {
    parameter_end = header_data_offset;
  }
  if (parameter_end == parameter_start) f.fail("parameter section" + at_byte(parameter_start) + " has 0 blocks");
  f.need(parameter_start, parameter_end - parameter_start, "parameter section");
  const Parameters params(f, parameter_start + 4, parameter_end);

  // --- counts ---------------------------------------------------------------------------
  const std::optional<int64_t> used = params.count("POINT:USED");
  if (!used && h.points != 0) f.fail("POINT:USED is missing and header word 2 says " + std::to_string(h.points) + " points");
  if (used && *used != h.points) {
    f.fail("header word 2 says " + std::to_string(h.points) + " points but POINT:USED says " + std::to_string(*used));
  }
  const int num_points = h.points;

  const std::optional<int64_t> channels_param = params.count("ANALOG:USED");
  if (!channels_param && h.analog_per_frame != 0) {
    f.fail("ANALOG:USED is missing and header word 3 says " + std::to_string(h.analog_per_frame) + " analog samples per frame");
  }
  const int64_t channels = channels_param.value_or(0);
  if (channels > 65535) f.fail("ANALOG:USED " + std::to_string(channels) + " is more than a C3D frame can hold");
  if (channels == 0 && h.analog_per_frame != 0) {
    f.fail("header word 3 says " + std::to_string(h.analog_per_frame) + " analog samples per frame but ANALOG:USED is 0");
  }
  if (channels > 0 && h.analog_per_frame % channels != 0) {
    f.fail("header word 3 (" + std::to_string(h.analog_per_frame) + " analog samples per frame) is not a multiple of ANALOG:USED (" +
           std::to_string(channels) + ")");
  }
  const int64_t analog_per_channel = channels > 0 ? h.analog_per_frame / channels : 0;
  if (channels > 0 && h.analog_samples_per_channel != 0 && h.analog_samples_per_channel != analog_per_channel) {
    f.fail("header word 10 says " + std::to_string(h.analog_samples_per_channel) + " analog samples per channel per frame, words 3 and ANALOG:USED give " +
           std::to_string(analog_per_channel));
  }

  const std::optional<double> scale_param = params.number("POINT:SCALE");
  const double scale = scale_param.value_or(h.scale);
  if (!std::isfinite(scale)) f.fail("the point scale (header words 7-8) is NaN or infinite");
  const bool has_frame_data = num_points > 0 || h.analog_per_frame > 0;
  if (scale == 0 && has_frame_data) f.fail("the point scale is 0 (POINT:SCALE / header words 7-8)");
  out.float_storage = scale < 0;
  out.point_scale = std::abs(scale);
  out.max_interpolation_gap = h.max_gap;

  int64_t frames = h.last_frame >= h.first_frame ? h.last_frame - h.first_frame + 1 : 0;
  if (const auto point_frames = params.count("POINT:FRAMES")) frames = std::max(frames, *point_frames);

  const std::optional<double> rate_param = params.number("POINT:RATE");
  const double rate = rate_param.value_or(h.rate);
  const std::string rate_source = rate_param ? "POINT:RATE" : "header frame rate (words 11-12)";
  if (!std::isfinite(rate) || rate < 0 || (rate == 0 && frames > 0)) {
    f.fail(rate_source + " is not a positive number (" + std::to_string(rate) + ")");
  }

  // --- where the frames are ---------------------------------------------------------------
  auto data_offset_of = [&](int64_t block) -> std::optional<std::size_t> {
    if (block < 2) return std::nullopt;
    const std::size_t offset = static_cast<std::size_t>(block - 1) * 512;
    if (offset < parameter_end && offset + 512 > parameter_start) return std::nullopt;
    return offset;
  };
  std::optional<std::size_t> data_start = data_offset_of(h.data_block);
  if (!data_start) {
    const std::optional<int64_t> param_block = params.count("POINT:DATA_START");
    if (param_block) data_start = data_offset_of(*param_block);
    if (!data_start && has_frame_data && frames > 0) {
      f.fail("data start block " + std::to_string(h.data_block) + " (header word 9" +
             (param_block ? ", POINT:DATA_START " + std::to_string(*param_block) : std::string()) +
             ") lies inside the header or parameter section");
    }
  }
  const std::size_t word = out.float_storage ? 4 : 2;
  const std::size_t frame_bytes = (4 * static_cast<std::size_t>(num_points) + static_cast<std::size_t>(h.analog_per_frame)) * word;
  if (frame_bytes > 0 && frames > 0) {
    const std::size_t start = data_start.value_or(0);
    const std::size_t available = start <= f.size() ? f.size() - start : 0;
    if (static_cast<uint64_t>(frames) > available / frame_bytes) {
      f.fail("truncated data: " + std::to_string(frames) + " frames of " + std::to_string(frame_bytes) + " bytes from byte " +
             std::to_string(start) + " need " + std::to_string(static_cast<uint64_t>(frames) * frame_bytes) + " bytes, the file holds " +
             std::to_string(available));
    }
  }
  const Eigen::Index num_frames = static_cast<Eigen::Index>(frames);

  // --- points ------------------------------------------------------------------------------
  MarkerTrajectories& pts = out.points;
  pts.rate_hz = rate;
  pts.first_frame = h.first_frame;
  const std::vector<std::string> units = params.string_series("POINT:UNITS");
  double to_metres = 0.001;
  pts.source_units = units.empty() || units[0].empty() ? "mm" : units[0];
  if (num_points > 0) std::tie(pts.source_units, to_metres) = point_units(pts.source_units, f);
  pts.up_axis = 'z';
  const std::vector<std::string> y_screen = params.string_series("POINT:Y_SCREEN");
  for (char c : y_screen.empty() ? std::string() : y_screen[0]) {  // "+Z", "-Y", ...
    const char lower = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == 'x' || lower == 'y' || lower == 'z') pts.up_axis = lower;
  }
  pts.labels = params.string_series("POINT:LABELS");
  pts.descriptions = params.string_series("POINT:DESCRIPTIONS");
  pts.labels.resize(static_cast<std::size_t>(num_points));
  pts.descriptions.resize(static_cast<std::size_t>(num_points));
  for (int m = 0; m < num_points; ++m) {
    if (pts.labels[static_cast<std::size_t>(m)].empty()) pts.labels[static_cast<std::size_t>(m)] = "point" + std::to_string(m + 1);
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  pts.positions.resize(num_frames, 3 * num_points);
  out.residuals.resize(num_frames, num_points);
  for (Eigen::Index t = 0; t < num_frames && num_points > 0; ++t) {
    std::size_t off = *data_start + static_cast<std::size_t>(t) * frame_bytes;
    for (int m = 0; m < num_points; ++m, off += 4 * word) {
      double xyz[3];
      bool valid;
      double residual;
      if (out.float_storage) {
        for (int c = 0; c < 3; ++c) xyz[c] = f.f32(off + 4 * static_cast<std::size_t>(c));
        const float w = f.f32(off + 12);
        valid = w >= 0 && w < 65536.0f;  // NaN fails too
        residual = valid ? (static_cast<int>(w) & 0xFF) * out.point_scale : -1;
      } else {
        for (int c = 0; c < 3; ++c) xyz[c] = f.i16(off + 2 * static_cast<std::size_t>(c)) * out.point_scale;
        const int16_t w = f.i16(off + 6);
        valid = w >= 0;
        residual = valid ? (w & 0xFF) * out.point_scale : -1;
      }
      valid = valid && std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]) &&
              !(xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0);
      for (int c = 0; c < 3; ++c) pts.positions(t, 3 * m + c) = valid ? xyz[c] * to_metres : nan;
      out.residuals(t, m) = valid ? residual * to_metres : -1;
    }
  }

  // --- analog --------------------------------------------------------------------------------
  AnalogChannels& an = out.analog;
  const auto num_channels = static_cast<std::size_t>(channels);
  an.labels = params.string_series("ANALOG:LABELS");
  an.descriptions = params.string_series("ANALOG:DESCRIPTIONS");
  an.units = params.string_series("ANALOG:UNITS");
  an.labels.resize(num_channels);
  an.descriptions.resize(num_channels);
  an.units.resize(num_channels);
  for (std::size_t c = 0; c < num_channels; ++c) {
    if (an.labels[c].empty()) an.labels[c] = "channel" + std::to_string(c + 1);
  }
  const std::optional<double> analog_rate = params.number("ANALOG:RATE");
  an.rate_hz = analog_rate.value_or(rate * static_cast<double>(analog_per_channel));
  if (an.rate_hz < 0) f.fail("ANALOG:RATE is negative");
  if (!options.read_analog || num_channels == 0 || analog_per_channel == 0) return out;

  std::vector<double> scales = params.number_series("ANALOG:SCALE");
  std::vector<double> offsets = params.number_series("ANALOG:OFFSET");
  scales.resize(std::max(scales.size(), num_channels), 1.0);
  offsets.resize(std::max(offsets.size(), num_channels), 0.0);
  const double gen_scale = params.number("ANALOG:GEN_SCALE").value_or(1.0);
  const std::vector<std::string> format = params.string_series("ANALOG:FORMAT");
  const bool unsigned_ints = !format.empty() && upper(format[0]) == "UNSIGNED";
  if (unsigned_ints) {
    for (double& o : offsets) o = o < 0 ? o + 65536 : o;  // an unsigned offset written as int16
  }
  an.samples.resize(num_frames * analog_per_channel, static_cast<Eigen::Index>(num_channels));
  for (Eigen::Index t = 0; t < num_frames; ++t) {
    std::size_t off = *data_start + static_cast<std::size_t>(t) * frame_bytes + 4 * static_cast<std::size_t>(num_points) * word;
    for (int64_t s = 0; s < analog_per_channel; ++s) {
      const Eigen::Index row = t * analog_per_channel + s;
      for (std::size_t c = 0; c < num_channels; ++c, off += word) {
        const double raw = out.float_storage ? f.f32(off) : unsigned_ints ? f.u16(off) : f.i16(off);
        an.samples(row, static_cast<Eigen::Index>(c)) = (raw - offsets[c]) * scales[c] * gen_scale;
      }
    }
  }
  return out;
}

}  // namespace sh::io
