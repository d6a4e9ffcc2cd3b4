// C3D motion-capture files: 3-D points (markers) and analog channels, read and written.
//
// All three processor types are read and written: Intel (little-endian, IEEE floats), DEC
// (little-endian integers, VAX F floats) and MIPS (big-endian, IEEE floats), with points stored
// as int16 scaled by the point scale or as float32. A point whose residual word is negative, or
// whose three coordinates are all exactly zero, is a gap (NaN). Positions come back in metres
// whatever POINT:UNITS says ("mm", "cm", "m"). Every problem with a file, however corrupt, is an
// sh::Error "<path>: <problem>" naming the record, parameter or byte offset.
//
// Which value wins when the file says a thing twice:
//   points        POINT:USED, which must agree with header word 2 (an error otherwise, or when
//                 POINT:USED is missing and the header claims points);
//   frames        header words 4/5, or POINT:FRAMES when it is larger (files > 65535 frames);
//   frame rate    POINT:RATE, else header words 11-12;
//   point scale   POINT:SCALE, else header words 7-8 (negative = float storage);
//   data start    header word 9, or POINT:DATA_START when word 9 points into the header or
//                 parameter section.
// Not read: events, force platforms, TRIAL:ACTUAL_*_FIELD, camera masks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sh/io/markers.h"
#include "sh/motion/types.h"

namespace sh::io {

struct AnalogChannels {
  std::vector<std::string> labels, descriptions, units;  // C each (empty strings if absent)
  double rate_hz = 0;                                    // samples per second per channel
  // N x C, N = frames x samples per frame; scaled: (raw - OFFSET) * SCALE * GEN_SCALE.
  motion::RowMatrixXd samples;

  int num_channels() const { return static_cast<int>(labels.size()); }
};

struct C3dOptions {
  bool read_analog = true;  // false: samples stay empty (labels, units, rate are still read)
};

struct C3dFile {
  // Labels are POINT:LABELS, LABELS2, ... concatenated and trimmed ("point<k>", 1-based, where
  // the file has too few); up_axis is the axis named by POINT:Y_SCREEN ("+Z" -> 'z'), else 'z'.
  MarkerTrajectories points;
  AnalogChannels analog;
  std::string processor;          // "intel", "dec" or "mips"
  bool float_storage = false;     // point scale < 0: points and analog stored as float32
  double point_scale = 0;         // |scale|, in the file's units per int16 step
  int max_interpolation_gap = 0;  // header word 6
  // T x M residuals in metres (the low byte of the 4th word times |scale|); -1 for a gap.
  motion::RowMatrixXd residuals;
};

C3dFile read_c3d(const std::filesystem::path& path, const C3dOptions& options = {});

struct C3dWriteOptions {
  std::string processor = "intel";  // "intel", "dec" or "mips"
  bool float_storage = true;        // false: int16 scaled by the point scale
  // The point scale in the file's units (points.source_units, "mm" when empty). 0 = from the
  // data range (max |coordinate| / 32000). Float files keep it (negated) as the residual unit.
  double int_scale = 0;
};

// Writes points (NaN -> gap with residual -1, valid points residual 0) and, when given and not
// empty, analog channels at an integer multiple of the point rate (int16 storage picks a scale
// per channel). Units follow points.source_units; Y_SCREEN follows up_axis. Atomic. In int16
// storage a valid point that rounds to (0, 0, 0) reads back as a gap (all-zero = no point).
void write_c3d(const std::filesystem::path& path, const MarkerTrajectories& points,
               const C3dWriteOptions& options = {}, const AnalogChannels* analog = nullptr);

// The DEC float coding (the reader decodes, the writer encodes), open to tests. VAX F: the
// first 16-bit word (little-endian) holds sign, 8-bit exponent (bias 128) and the top 7
// fraction bits, the second word the low 16; value = 0.1fff... (binary) x 2^(exponent - 128).
namespace c3d_detail {
float vax_f_to_float(const uint8_t bytes[4]);  // exponent 0: 0, or NaN for the reserved operand
void float_to_vax_f(float value, uint8_t bytes[4]);  // saturates beyond the VAX range; NaN -> reserved
}  // namespace c3d_detail

}  // namespace sh::io
