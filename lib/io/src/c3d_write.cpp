// C3D writing: header block, one parameter section (POINT and, with analog data, ANALOG groups),
// then the frames, every number in the chosen processor's coding.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/c3d.h"

namespace sh::io {

namespace c3d_detail {

void float_to_vax_f(float value, uint8_t b[4]) {
  uint32_t high = 0, low = 0;
  if (std::isnan(value)) {
    high = 0x8000u;  // the reserved operand: sign set, exponent 0
  } else if (value != 0) {
    int exponent = 0;
    const double fraction = std::frexp(std::fabs(static_cast<double>(value)), &exponent);  // [0.5, 1)
    uint32_t mantissa = static_cast<uint32_t>(std::lround(std::ldexp(fraction, 24)));
    if (mantissa == (1u << 24)) {  // rounding carried into a new bit
      mantissa >>= 1;
      ++exponent;
    }
    int biased = exponent + 128;
    if (biased > 255) {  // beyond the VAX range: the largest value
      biased = 255;
      mantissa = (1u << 24) - 1;
    }
    if (biased >= 1) {
      const uint32_t bits = mantissa & 0x7FFFFFu;  // the leading 1 is implied
      high = (value < 0 ? 0x8000u : 0u) | (static_cast<uint32_t>(biased) << 7) | (bits >> 16);
      low = bits & 0xFFFFu;
    }  // else: below the smallest VAX number, written as 0
  }
  b[0] = static_cast<uint8_t>(high & 0xFF);
  b[1] = static_cast<uint8_t>(high >> 8);
  b[2] = static_cast<uint8_t>(low & 0xFF);
  b[3] = static_cast<uint8_t>(low >> 8);
}

}  // namespace c3d_detail

namespace {

enum class Processor { kIntel = 84, kDec = 85, kMips = 86 };

class Encoder {
 public:
  explicit Encoder(Processor p) : processor_(p) {}
  void u8(std::string& s, int v) const { s.push_back(static_cast<char>(static_cast<uint8_t>(v))); }
  void u16(std::string& s, int v) const {
    const auto w = static_cast<uint16_t>(v);
    const bool big_endian = processor_ == Processor::kMips;
    u8(s, big_endian ? w >> 8 : w & 0xFF);
    u8(s, big_endian ? w & 0xFF : w >> 8);
  }
  void f32(std::string& s, double v) const {
    uint8_t b[4];
    const auto value = static_cast<float>(v);
    if (processor_ == Processor::kDec) {
      c3d_detail::float_to_vax_f(value, b);
    } else {
      uint32_t bits;
      std::memcpy(&bits, &value, 4);
      for (int k = 0; k < 4; ++k) b[k] = static_cast<uint8_t>(bits >> (processor_ == Processor::kMips ? 8 * (3 - k) : 8 * k));
    }
    s.append(reinterpret_cast<const char*>(b), 4);
  }

 private:
  Processor processor_;
};

class ParameterSection {
 public:
  ParameterSection(const Encoder& enc, std::string where) : enc_(enc), where_(std::move(where)) {}

  void group(int id, const std::string& name, const std::string& description) {
    std::string body;
    enc_.u8(body, static_cast<int>(description.size()));
    body += description;
    record(name, -id, body);
  }
  void int16s(int group, const std::string& name, const std::vector<int>& values) {
    std::string body = header(2, values.size() == 1 ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
    for (int v : values) enc_.u16(body, v);
    finish(group, name, body);
  }
  void floats(int group, const std::string& name, const std::vector<double>& values) {
    std::string body = header(4, values.size() == 1 ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
    for (double v : values) enc_.f32(body, v);
    finish(group, name, body);
  }
  void text(int group, const std::string& name, const std::string& value) {
    std::string body = header(-1, {static_cast<int>(value.size())});
    finish(group, name, body + value);
  }
  // Strings padded to one length, dims [length, count]; split over NAME, NAME2, ... because
  // a dimension is one byte and a record must fit its 16-bit offset.
  void strings(int group, const std::string& name, const std::vector<std::string>& values) {
    std::size_t length = 1;
    for (const std::string& v : values) length = std::max(length, v.size());
    if (length > 255) throw Error(where_, "label '" + values.front().substr(0, 40) + "...' of " + name + " is longer than 255 characters");
    const std::size_t per_record = std::min<std::size_t>(255, 32000 / length);
    std::size_t done = 0;
    for (int k = 1; done < values.size() || k == 1; ++k) {
      const std::size_t n = std::min(per_record, values.size() - done);
      std::string body = header(-1, {static_cast<int>(length), static_cast<int>(n)});
      for (std::size_t i = 0; i < n; ++i) body += values[done + i] + std::string(length - values[done + i].size(), ' ');
      finish(group, k == 1 ? name : name + std::to_string(k), body);
      done += n;
    }
  }

  // The section: 4-byte preamble, the records, zero padding to whole blocks.
  std::string bytes(Processor processor) const {
    std::string out;
    enc_.u8(out, 1);
    enc_.u8(out, 0x50);
    const std::size_t blocks = (4 + records_.size() + 1 + 511) / 512;
    if (blocks > 255) throw Error(where_, "the parameters need " + std::to_string(blocks) + " blocks, more than a C3D file can hold (255)");
    enc_.u8(out, static_cast<int>(blocks));
    enc_.u8(out, static_cast<int>(processor));
    out += records_;
    out.resize(blocks * 512, '\0');
    return out;
  }
  std::size_t size_in_blocks() const { return (4 + records_.size() + 1 + 511) / 512; }

 private:
  std::string header(int type, const std::vector<int>& dims) const {
    std::string h;
    enc_.u8(h, type);
    enc_.u8(h, static_cast<int>(dims.size()));
    for (int d : dims) {
      if (d > 255) throw Error(where_, "a parameter needs " + std::to_string(d) + " entries, more than one C3D dimension (255)");
      enc_.u8(h, d);
    }
    return h;
  }
  void finish(int group, const std::string& name, std::string body) {
    enc_.u8(body, 0);  // no description
    record(name, group, body);
  }
  void record(const std::string& name, int id, const std::string& body) {
    // The offset to the next record counts from the offset field itself.
    const std::size_t to_next = 2 + body.size();
    if (to_next > 32767) throw Error(where_, "parameter " + name + " is too large for one record");
    enc_.u8(records_, static_cast<int>(name.size()));
    enc_.u8(records_, id);
    records_ += name;
    enc_.u16(records_, static_cast<int>(to_next));
    records_ += body;
  }

  const Encoder& enc_;
  std::string where_;
  std::string records_;
};

double metres_per_unit(const std::string& units, const std::string& where) {
  if (units == "mm") return 0.001;
  if (units == "cm") return 0.01;
  if (units == "m") return 1.0;
  throw Error(where, "cannot write units '" + units + "' (mm, cm or m)");
}

}  // namespace

void write_c3d(const std::filesystem::path& path, const MarkerTrajectories& points, const C3dWriteOptions& options,
               const AnalogChannels* analog) {
  const std::string where = path.string();
  std::string proc_name = options.processor;
  for (char& c : proc_name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  Processor processor;
  if (proc_name == "intel") processor = Processor::kIntel;
  else if (proc_name == "dec") processor = Processor::kDec;
  else if (proc_name == "mips") processor = Processor::kMips;
  else throw Error(where, "unknown C3D processor '" + options.processor + "' (intel, dec or mips)");

  const int num_markers = points.num_markers();
  const Eigen::Index frames = points.positions.rows();
  if (points.positions.cols() != 3 * static_cast<Eigen::Index>(num_markers)) {
    throw Error(where, "positions have " + std::to_string(points.positions.cols()) + " columns for " + std::to_string(num_markers) + " labels");
  }
  if (!points.descriptions.empty() && points.descriptions.size() != points.labels.size()) {
    throw Error(where, "there are " + std::to_string(points.descriptions.size()) + " descriptions for " + std::to_string(num_markers) + " labels");
  }
  if (num_markers > 32767) throw Error(where, "a C3D file holds at most 32767 points");
  if (!std::isfinite(points.rate_hz) || points.rate_hz <= 0) throw Error(where, "the frame rate must be a positive number");
  std::string units = points.source_units.empty() ? "mm" : points.source_units;
  for (char& c : units) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const double units_per_metre = 1.0 / metres_per_unit(units, where);
  if (!std::isfinite(options.int_scale) || options.int_scale < 0) throw Error(where, "int_scale must be >= 0 (0 = automatic)");

  double largest = 0;  // |coordinate| in file units
  for (Eigen::Index i = 0; i < points.positions.size(); ++i) {
    const double v = points.positions.data()[i];
    if (std::isinf(v)) throw Error(where, "positions hold an infinite value");
    if (!std::isnan(v)) largest = std::max(largest, std::fabs(v) * units_per_metre);
  }
  // Rounded to float first: the file stores a float, and quantising with the stored value keeps
  // every coordinate within half a step of what the reader reconstructs.
  double scale = static_cast<float>(options.int_scale > 0 ? options.int_scale : largest > 0 ? largest / 32000.0 : 1.0);
  if (scale < 1e-30 && options.float_storage && options.int_scale == 0) scale = 1.0;  // tiny data; the scale is unused
  if (scale < 1e-30) throw Error(where, "int_scale " + std::to_string(options.int_scale) + " is too small for a float");
  if (!options.float_storage && std::lround(largest / scale) > 32767) {
    throw Error(where, "int_scale " + std::to_string(scale) + " cannot hold coordinate " + std::to_string(largest) + " " + units + " in int16");
  }

  // Analog channels: an integer number of samples per point frame.
  const bool with_analog = analog != nullptr && analog->samples.cols() > 0;
  const Eigen::Index channels = with_analog ? analog->samples.cols() : 0;
  int per_frame = 0;
  std::vector<double> analog_scales(static_cast<std::size_t>(channels), 1.0);
  if (with_analog) {
    const double ratio = analog->rate_hz / points.rate_hz;
    per_frame = static_cast<int>(std::lround(ratio));
    if (!std::isfinite(ratio) || per_frame < 1 || std::fabs(ratio - per_frame) > 1e-6 * ratio) {
      throw Error(where, "the analog rate " + std::to_string(analog->rate_hz) + " Hz is not a whole multiple of the point rate");
    }
    if (analog->samples.rows() != frames * per_frame) {
      throw Error(where, "analog samples have " + std::to_string(analog->samples.rows()) + " rows, expected " + std::to_string(frames * per_frame));
    }
    if (channels > 255 || channels * per_frame > 65535) throw Error(where, "too many analog channels or samples per frame for a C3D file");
    for (const auto* list : {&analog->labels, &analog->descriptions, &analog->units}) {
      if (!list->empty() && static_cast<Eigen::Index>(list->size()) != channels) {
        throw Error(where, "analog labels/descriptions/units do not match the " + std::to_string(channels) + " channels");
      }
    }
    for (Eigen::Index c = 0; c < channels; ++c) {
      const double peak = analog->samples.col(c).cwiseAbs().maxCoeff();
      if (!std::isfinite(peak)) throw Error(where, "analog channel " + std::to_string(c + 1) + " holds NaN or infinite values");
      if (!options.float_storage && peak > 0) analog_scales[static_cast<std::size_t>(c)] = static_cast<float>(peak / 32000.0);
    }
  }
  const int analog_per_frame = static_cast<int>(channels) * per_frame;

  const Encoder enc(processor);
  const double signed_scale = options.float_storage ? -scale : scale;
  const int first_frame = std::clamp(points.first_frame, 1, 65535);
  constexpr int kPoint = 1, kAnalog = 2;
  auto parameters = [&](int data_start) {
    ParameterSection section(enc, where);
    section.group(kPoint, "POINT", "3-D point parameters");
    section.int16s(kPoint, "USED", {num_markers});
    section.floats(kPoint, "SCALE", {signed_scale});
    section.floats(kPoint, "RATE", {points.rate_hz});
    if (frames > 32767) section.floats(kPoint, "FRAMES", {static_cast<double>(frames)});
    else section.int16s(kPoint, "FRAMES", {static_cast<int>(frames)});
    section.int16s(kPoint, "DATA_START", {data_start});
    section.text(kPoint, "UNITS", units);
    section.strings(kPoint, "LABELS", points.labels);
    section.strings(kPoint, "DESCRIPTIONS",
                    points.descriptions.empty() ? std::vector<std::string>(points.labels.size()) : points.descriptions);
    section.text(kPoint, "X_SCREEN", "+X");
    section.text(kPoint, "Y_SCREEN", std::string("+") + static_cast<char>(std::toupper(points.up_axis == 'y' ? 'y' : 'z')));
    if (with_analog) {
      const std::vector<std::string> blank(static_cast<std::size_t>(channels));
      std::vector<std::string> labels = analog->labels;
      for (std::size_t c = labels.size(); c < blank.size(); ++c) labels.push_back("channel" + std::to_string(c + 1));
      section.group(kAnalog, "ANALOG", "analog channels");
      section.int16s(kAnalog, "USED", {static_cast<int>(channels)});
      section.strings(kAnalog, "LABELS", labels);
      section.strings(kAnalog, "DESCRIPTIONS", analog->descriptions.empty() ? blank : analog->descriptions);
      section.strings(kAnalog, "UNITS", analog->units.empty() ? blank : analog->units);
      section.floats(kAnalog, "RATE", {analog->rate_hz});
      section.floats(kAnalog, "GEN_SCALE", {1.0});
      section.floats(kAnalog, "SCALE", analog_scales);
      section.int16s(kAnalog, "OFFSET", std::vector<int>(static_cast<std::size_t>(channels), 0));
      section.text(kAnalog, "FORMAT", "SIGNED");
      section.int16s(kAnalog, "BITS", {16});
    }
    return section;
  };
  // The data start depends only on the section's size, which the value does not change.
  const int data_block = 2 + static_cast<int>(parameters(0).size_in_blocks());
  const std::string parameter_bytes = parameters(data_block).bytes(processor);

  std::string out;
  enc.u8(out, 2);  // parameters start at block 2
  enc.u8(out, 0x50);
  enc.u16(out, num_markers);
  enc.u16(out, analog_per_frame);
  enc.u16(out, first_frame);
  enc.u16(out, static_cast<int>(std::min<int64_t>(first_frame + frames - 1, 65535)));
  enc.u16(out, 0);  // max interpolation gap
  enc.f32(out, signed_scale);
  enc.u16(out, data_block);
  enc.u16(out, per_frame);
  enc.f32(out, points.rate_hz);
  out.resize(512, '\0');
  out += parameter_bytes;

  for (Eigen::Index t = 0; t < frames; ++t) {
    for (int m = 0; m < num_markers; ++m) {
      const Eigen::Vector3d p = points.at(static_cast<int>(t), m) * units_per_metre;
      const bool gap = p.array().isNaN().any();
      for (int c = 0; c < 3; ++c) {
        if (options.float_storage) enc.f32(out, gap ? 0.0 : p(c));
        else enc.u16(out, gap ? 0 : static_cast<int>(std::lround(p(c) / scale)));
      }
      if (options.float_storage) enc.f32(out, gap ? -1.0 : 0.0);
      else enc.u16(out, gap ? -1 : 0);
    }
    for (int s = 0; s < per_frame; ++s) {
      for (Eigen::Index c = 0; c < channels; ++c) {
        const double v = analog->samples(t * per_frame + s, c);
        if (options.float_storage) enc.f32(out, v);
        else enc.u16(out, static_cast<int>(std::lround(v / analog_scales[static_cast<std::size_t>(c)])));
      }
    }
  }
  out.resize((out.size() + 511) / 512 * 512, '\0');
  write_file_atomic(path, out);
}

}  // namespace sh::io
