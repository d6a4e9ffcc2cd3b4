// .npy parsing and writing, without numpy: round trips, hand-made headers, every error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "io_test_util.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

using test::put_u16;
using test::put_u32;

// A .npy file from a header dict text and raw data, padded as numpy pads.
std::string handmade_npy(const std::string& dict, const std::string& data, int major = 1) {
  const std::size_t preamble = major == 1 ? 10 : 12;
  std::string header = dict;
  while ((preamble + header.size() + 1) % 64 != 0) header.push_back(' ');
  header.push_back('\n');
  std::string out("\x93NUMPY", 6);
  out.push_back(static_cast<char>(major));
  out.push_back('\0');
  if (major == 1) {
    put_u16(out, static_cast<uint32_t>(header.size()));
  } else {
    put_u32(out, static_cast<uint32_t>(header.size()));
  }
  return out + header + data;
}

std::string doubles_bytes(const std::vector<double>& v) {
  std::string s;
  for (double x : v) test::put_raw(s, x);
  return s;
}

// Values each dtype can hold exactly.
std::vector<double> sample_values(DType dtype, int64_t n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    switch (dtype) {
      case DType::kF4: v[i] = 0.25 * static_cast<double>(i) - 3.5; break;
      case DType::kF8: v[i] = std::sin(0.1 * static_cast<double>(i)) * 1e3; break;
      case DType::kI4: v[i] = static_cast<double>(i * 1000003 % 200001) - 100000.0; break;
      case DType::kI8: v[i] = static_cast<double>(i) * 4.0e12 - 7.0; break;
      case DType::kBool: v[i] = static_cast<double>(i % 3 == 0); break;
      case DType::kU1: v[i] = static_cast<double>(i * 37 % 256); break;
      case DType::kI1: v[i] = static_cast<double>(i * 37 % 256) - 128.0; break;
      case DType::kI2: v[i] = static_cast<double>(i * 7919 % 65536) - 32768.0; break;
      case DType::kU2: v[i] = static_cast<double>(i * 7919 % 65536); break;
      // SMPL-X stores the kintree root as 2^32 - 1 in a <u4 array.
      case DType::kU4: v[i] = i == 0 ? 4294967295.0 : static_cast<double>(i * 1000003); break;
      case DType::kU8: v[i] = i == 0 ? 1.8446744073709550e19 : static_cast<double>(i) * 4.0e12; break;
      case DType::kUnicode: break;
    }
  }
  return v;
}

TEST(IoNpy, RoundTripEveryDtypeAndShape) {
  const std::vector<DType> dtypes{DType::kF4, DType::kF8, DType::kI4, DType::kI8, DType::kBool, DType::kU1,
                                  DType::kI1, DType::kI2, DType::kU2, DType::kU4, DType::kU8};
  const std::vector<std::vector<int64_t>> shapes{{}, {7}, {3, 4}, {2, 3, 5}, {0, 3}, {1, 1, 1, 2}};
  const auto dir = sh::testing::temp_dir("npy_round_trip");
  for (DType dtype : dtypes) {
    for (const auto& shape : shapes) {
      int64_t n = 1;
      for (int64_t e : shape) n *= e;
      const std::vector<double> values = sample_values(dtype, n);
      const NpyArray a = make_array(values, shape, dtype);
      EXPECT_EQ(a.size(), n);
      EXPECT_EQ(static_cast<int64_t>(a.data.size()), n * a.item_size);

      const std::string bytes = serialize_npy(a);
      // numpy's alignment: data starts on a 64-byte boundary, header ends with '\n'.
      const std::size_t header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
      EXPECT_EQ((10 + header_len) % 64, 0u);
      EXPECT_EQ(bytes[10 + header_len - 1], '\n');
      EXPECT_NE(bytes.find(dtype_descr(dtype)), std::string::npos);

      const NpyArray b = parse_npy(bytes, "mem");
      EXPECT_EQ(b.dtype, dtype);
      EXPECT_EQ(b.shape, shape);
      EXPECT_EQ(b.item_size, a.item_size);
      EXPECT_EQ(b.data, a.data);
      EXPECT_EQ(b.to_doubles(), values) << dtype_descr(dtype) << " ndim " << shape.size();

      const auto file = dir / "a.npy";
      write_npy(file, a);
      const NpyArray c = read_npy(file);
      EXPECT_EQ(c.data, a.data);
      EXPECT_EQ(c.shape, shape);
      EXPECT_EQ(c.where, file.string());
    }
  }
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);  // no temp files left beside the output
}

TEST(IoNpy, HeaderTextIsWhatNumpyWrites) {
  const std::string bytes = serialize_npy(make_array(std::vector<double>(6, 1.0), {2, 3}, DType::kF8));
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_NE(bytes.find("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"), std::string::npos);
  const std::string one = serialize_npy(make_vector({1, 2, 3}, DType::kI8));
  EXPECT_NE(one.find("'shape': (3,)"), std::string::npos);
  const std::string scalar = serialize_npy(make_scalar(30));
  EXPECT_NE(scalar.find("'descr': '<i4'"), std::string::npos);
  EXPECT_NE(scalar.find("'shape': ()"), std::string::npos);
}

TEST(IoNpy, ManyDimensionsNeedVersionTwoHeader) {
  // 30000 unit dimensions ("1, " each) make a header longer than version 1.0's 65535 bytes.
  const std::vector<int64_t> shape(30000, 1);
  const NpyArray a = make_array({4.5}, shape, DType::kF8);
  const std::string bytes = serialize_npy(a);
  EXPECT_EQ(bytes[6], '\x02');
  const NpyArray b = parse_npy(bytes, "mem");
  EXPECT_EQ(b.shape.size(), 30000u);
  EXPECT_EQ(b.to_scalar(), 4.5);
}

TEST(IoNpy, StringsRoundTrip) {
  for (const std::string s : {"smplx2020", "neutral", "", "Grüße, 世界 😀"}) {
    const NpyArray a = make_string(s);
    EXPECT_EQ(a.dtype, DType::kUnicode);
    const std::string bytes = serialize_npy(a);
    const NpyArray b = parse_npy(bytes, "mem");
    EXPECT_EQ(b.dtype, DType::kUnicode);
    EXPECT_TRUE(b.shape.empty());
    EXPECT_EQ(b.to_string(), s);
  }
  // "Grüße, 世界 😀" has 11 code points: '<U11', 44 bytes.
  const NpyArray a = make_string("Grüße, 世界 😀");
  EXPECT_EQ(a.item_size, 44);
  EXPECT_NE(serialize_npy(a).find("'<U11'"), std::string::npos);
  EXPECT_THROW(a.to_doubles(), sh::Error);
}

TEST(IoNpy, StringArrayReadsEveryElement) {
  // A (3,) '<U4' array: "ab", "cdef", "" (numpy pads with NULs).
  std::string data;
  auto put = [&](const std::u32string& s) {
    for (int i = 0; i < 4; ++i) put_u32(data, i < static_cast<int>(s.size()) ? s[i] : 0);
  };
  put(U"ab");
  put(U"cdef");
  put(U"");
  const NpyArray a = parse_npy(handmade_npy("{'descr': '<U4', 'fortran_order': False, 'shape': (3,), }", data), "m");
  EXPECT_EQ(a.item_size, 16);
  EXPECT_EQ(a.to_strings(), (std::vector<std::string>{"ab", "cdef", ""}));
  EXPECT_EQ(a.to_string(), "ab");
}

TEST(IoNpy, FortranOrderIsTransposedToCOrder) {
  // Element (i, j, k) of a (2, 3, 4) array holds 100 i + 10 j + k; in Fortran order i runs fastest.
  std::vector<double> fortran;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 2; ++i) fortran.push_back(100 * i + 10 * j + k);
  const NpyArray a = parse_npy(
      handmade_npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3, 4), }", doubles_bytes(fortran)), "f");
  ASSERT_EQ(a.shape, (std::vector<int64_t>{2, 3, 4}));
  const std::vector<double> c = a.to_doubles();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) EXPECT_EQ(c[(i * 3 + j) * 4 + k], 100 * i + 10 * j + k);

  // 2-D: a (2, 3) Fortran matrix as a row-major Eigen matrix.
  const NpyArray m = parse_npy(
      handmade_npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }", doubles_bytes({1, 4, 2, 5, 3, 6})), "f");
  const motion::RowMatrixXd mat = m.to_matrix();
  EXPECT_EQ(mat(0, 0), 1);
  EXPECT_EQ(mat(0, 2), 3);
  EXPECT_EQ(mat(1, 0), 4);
  EXPECT_EQ(mat(1, 2), 6);

  // 1-D Fortran order is the same as C order.
  const NpyArray v = parse_npy(
      handmade_npy("{'descr': '<f8', 'fortran_order': True, 'shape': (3,), }", doubles_bytes({7, 8, 9})), "f");
  EXPECT_EQ(v.to_doubles(), (std::vector<double>{7, 8, 9}));
}

TEST(IoNpy, AcceptsVersionTwoThreeAndOldHeaders) {
  const std::string data = doubles_bytes({1.5, -2.5});
  for (int major : {2, 3}) {
    const NpyArray a = parse_npy(handmade_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", data, major), "v");
    EXPECT_EQ(a.to_doubles(), (std::vector<double>{1.5, -2.5})) << "version " << major;
  }
  // Python 2 numpy wrote long integers; other writers use double quotes and other key orders.
  const NpyArray old = parse_npy(handmade_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1L, 2L), }", data), "o");
  EXPECT_EQ(old.shape, (std::vector<int64_t>{1, 2}));
  const NpyArray dq = parse_npy(handmade_npy("{\"shape\": (2,), \"fortran_order\": False, \"descr\": \"<f8\"}", data), "d");
  EXPECT_EQ(dq.to_doubles()[1], -2.5);
  // Trailing data beyond the shape is ignored, as numpy ignores it.
  const NpyArray extra = parse_npy(handmade_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", data), "e");
  EXPECT_EQ(extra.to_doubles(), std::vector<double>{1.5});
}

TEST(IoNpy, BadMagicIsAnError) {
  EXPECT_SH_ERROR(parse_npy("hello world, not numpy at all", "x.npy"), "x.npy: ", "magic");
  EXPECT_SH_ERROR(parse_npy("", "x.npy"), "x.npy", "magic");
  EXPECT_SH_ERROR(parse_npy(std::string("\x93NUMPY", 6), "x.npy"), "x.npy", "truncated");
}

TEST(IoNpy, UnknownVersionIsAnError) {
  std::string bytes = serialize_npy(make_scalar(1));
  bytes[6] = 4;
  EXPECT_SH_ERROR(parse_npy(bytes, "v.npy"), "v.npy", "version 4.0");
}

TEST(IoNpy, HeaderParseErrors) {
  const std::string data = doubles_bytes({1, 2});
  const std::vector<std::string> bad{
      "{'descr': '<f8', 'fortran_order': False}",                            // no shape
      "{'descr': '<f8', 'shape': (2,)}",                                     // no fortran_order
      "{'fortran_order': False, 'shape': (2,)}",                             // no descr
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1}",     // extra key
      "{'descr': '<f8', 'fortran_order': False, 'shape': (-2,)}",            // negative extent
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2.5,)}",           // not an integer
      "{'descr': '<f8', 'fortran_order': 0, 'shape': (2,)}",                 // not a bool
      "{'descr': '<f8', 'fortran_order': False, 'shape': 2}",                // not a tuple
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)",              // unterminated
      "['descr', '<f8']",                                                    // not a dict
      "{'descr': '<f8, 'fortran_order': False, 'shape': (2,)}",              // broken string
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} junk",        // trailing text
      "{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2,)}",             // unknown name
      "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,)}",  // too large
      std::string(40, '(') + std::string(40, ')'),                           // deep nesting
  };
  for (const std::string& dict : bad) {
    EXPECT_SH_ERROR(parse_npy(handmade_npy(dict, data), "h.npy"), "h.npy: ");
  }
  // A header length pointing past the end of the file.
  std::string bytes = handmade_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", "");
  bytes[8] = '\xff';
  bytes[9] = '\x7f';
  EXPECT_SH_ERROR(parse_npy(bytes, "h.npy"), "h.npy", "truncated .npy header");
}

TEST(IoNpy, BigEndianIsAClearError) {
  std::string data;
  for (int i = 0; i < 8; ++i) data.push_back(0);
  EXPECT_SH_ERROR(parse_npy(handmade_npy("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", data), "b.npy"),
                  "b.npy", "big-endian", "'>f8'");
  EXPECT_SH_ERROR(parse_npy(handmade_npy("{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }", data), "b.npy"),
                  "big-endian");
  // One-byte types have no byte order, so '>u1' is fine.
  const NpyArray u = parse_npy(handmade_npy("{'descr': '>u1', 'fortran_order': False, 'shape': (8,), }", data), "b");
  EXPECT_EQ(u.dtype, DType::kU1);
}

TEST(IoNpy, UnknownDtypeIsAnError) {
  const std::string data(64, '\0');
  for (const std::string descr : {"<c16", "<i16", "<f2", "<u3", "|S5", "<M8[ns]", "", "<"}) {
    EXPECT_SH_ERROR(
        parse_npy(handmade_npy("{'descr': '" + descr + "', 'fortran_order': False, 'shape': (2,), }", data), "d.npy"),
        "d.npy", "unknown dtype");
  }
  EXPECT_SH_ERROR(parse_npy(handmade_npy("{'descr': [('a', '<f4'), ('b', '<i4')], 'fortran_order': False, "
                                         "'shape': (2,), }", data), "s.npy"),
                  "s.npy", "structured");
}

TEST(IoNpy, UnsignedAndSmallIntegersAreRead) {
  // Headers as numpy writes them: np.array([4294967295, 0, 7], dtype='<u4') (the SMPL-X kintree
  // root), np.array([-3, 5], dtype='<i2').
  std::string u4(12, '\0');
  for (int b = 0; b < 4; ++b) u4[b] = '\xff';
  u4[8] = 7;
  const NpyArray a = parse_npy(handmade_npy("{'descr': '<u4', 'fortran_order': False, 'shape': (3,), }", u4), "k.npy");
  EXPECT_EQ(a.dtype, DType::kU4);
  EXPECT_EQ(a.to_doubles(), (std::vector<double>{4294967295.0, 0.0, 7.0}));
  const std::string i2{'\xfd', '\xff', '\x05', '\x00'};
  const NpyArray b = parse_npy(handmade_npy("{'descr': '<i2', 'fortran_order': False, 'shape': (2,), }", i2), "s.npy");
  EXPECT_EQ(b.to_doubles(), (std::vector<double>{-3.0, 5.0}));
  EXPECT_THROW(make_array(std::vector<double>{-1.0}, {1}, DType::kU4), std::invalid_argument);
  EXPECT_THROW(make_array(std::vector<double>{40000.0}, {1}, DType::kI2), std::invalid_argument);
}

TEST(IoNpy, ObjectArrayIsAnError) {
  const std::string pickle = "\x80\x04\x95\x10\x00\x00\x00\x00\x00\x00\x00}\x94\x8c\x01" "a\x94K\x01s.";
  EXPECT_SH_ERROR(parse_npy(handmade_npy("{'descr': '|O', 'fortran_order': False, 'shape': (), }", pickle), "o.npy"),
                  "o.npy", "pickled");
}

TEST(IoNpy, ShortDataIsAnError) {
  const std::string bytes = serialize_npy(make_array(std::vector<double>(10, 1.0), {10}, DType::kF8));
  EXPECT_SH_ERROR(parse_npy(bytes.substr(0, bytes.size() - 1), "s.npy"), "s.npy", "data shorter than the shape");
  // A shape whose byte count overflows 64 bits.
  EXPECT_SH_ERROR(parse_npy(handmade_npy("{'descr': '<f8', 'fortran_order': False, "
                                         "'shape': (4294967296, 4294967296), }", "abcdefgh"), "s.npy"),
                  "data shorter");
}

TEST(IoNpy, ReadNpyFileErrors) {
  const auto dir = sh::testing::temp_dir("npy_file_errors");
  EXPECT_SH_ERROR(read_npy(dir / "absent.npy"), (dir / "absent.npy").string());
  test::write_bytes(dir / "empty.npy", "");
  EXPECT_SH_ERROR(read_npy(dir / "empty.npy"), (dir / "empty.npy").string(), "empty");
}

TEST(IoNpy, Conversions) {
  const NpyArray m = make_array(std::vector<double>{1, 2, 3, 4, 5, 6}, {2, 3}, DType::kF4);
  const motion::RowMatrixXd mat = m.to_matrix();
  ASSERT_EQ(mat.rows(), 2);
  ASSERT_EQ(mat.cols(), 3);
  EXPECT_EQ(mat(1, 0), 4);
  const motion::RowMatrixXd row = make_vector({1, 2, 3}).to_matrix();
  EXPECT_EQ(row.rows(), 1);
  EXPECT_EQ(row.cols(), 3);
  const motion::RowMatrixXd one = make_scalar(30).to_matrix();
  EXPECT_EQ(one.rows(), 1);
  EXPECT_EQ(one(0, 0), 30);
  EXPECT_EQ(make_scalar(30).to_scalar(), 30);
  EXPECT_EQ(make_scalar(1, DType::kBool).to_scalar(), 1);

  NpyArray cube = make_array(std::vector<double>(8, 0.0), {2, 2, 2}, DType::kF8);
  cube.where = "f.npz[cube]";
  EXPECT_SH_ERROR(cube.to_matrix(), "f.npz[cube]", "(2, 2, 2)");
  EXPECT_SH_ERROR(cube.to_scalar(), "f.npz[cube]", "single value");
  EXPECT_SH_ERROR(cube.to_string(), "f.npz[cube]", "string");
  EXPECT_SH_ERROR(make_string("x").to_matrix(), "strings");

  // Round-trip through matrices keeps row-major order.
  motion::RowMatrixXd src(2, 2);
  src << 1, 2, 3, 4;
  EXPECT_EQ(make_array(src, DType::kF8).to_doubles(), (std::vector<double>{1, 2, 3, 4}));
}

TEST(IoNpy, BuildersRejectMisuse) {
  EXPECT_THROW(make_array(std::vector<double>{1, 2, 3}, {2, 2}, DType::kF4), std::invalid_argument);
  EXPECT_THROW(make_scalar(1e12, DType::kI4), std::invalid_argument);
  EXPECT_THROW(make_scalar(std::nan(""), DType::kI8), std::invalid_argument);
  EXPECT_THROW(make_scalar(256, DType::kU1), std::invalid_argument);
  EXPECT_THROW(make_array(std::vector<double>{1}, {1}, DType::kUnicode), std::invalid_argument);
  NpyArray broken = make_vector({1, 2});
  broken.data.pop_back();
  EXPECT_THROW(serialize_npy(broken), std::invalid_argument);
  // Integers round to the nearest value rather than truncating.
  EXPECT_EQ(make_scalar(2.9999999, DType::kI8).to_scalar(), 3);
}

TEST(IoNpy, RequireShapeNamesBothShapes) {
  const NpyArray a = make_array(std::vector<double>(6, 0.0), {2, 3});
  EXPECT_NO_THROW(require_shape(a, {2, 3}, "f.npz", "poses"));
  EXPECT_NO_THROW(require_shape(a, {-1, 3}, "f.npz", "poses"));
  EXPECT_SH_ERROR(require_shape(a, {-1, 165}, "f.npz", "poses"), "f.npz: array 'poses' has shape (2, 3), expected (any, 165)");
  EXPECT_SH_ERROR(require_shape(a, {6}, "f.npz", "poses"), "expected (6,)");
}

// Garbage must give sh::Error (or, rarely, a valid array), never a crash or another exception.
TEST(IoNpy, GarbageNeverCrashes) {
  std::mt19937 rng(1234);
  const std::string valid = serialize_npy(make_array(sample_values(DType::kF8, 12), {3, 4}, DType::kF8));
  int errors = 0;
  // Every truncation of a valid file is an error.
  for (std::size_t n = 0; n < valid.size(); ++n) {
    EXPECT_THROW(parse_npy(valid.substr(0, n), "t.npy"), sh::Error) << "length " << n;
  }
  // Random edits of the header and random bytes after a valid magic.
  for (int iter = 0; iter < 3000; ++iter) {
    std::string bytes = valid;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) bytes[rng() % 128] = static_cast<char>(rng() % 256);
    if (iter % 3 == 0) {
      bytes = std::string("\x93NUMPY\x01\x00", 8);
      const std::size_t n = rng() % 200;
      for (std::size_t i = 0; i < n; ++i) bytes.push_back(static_cast<char>(rng() % 256));
    }
    try {
      const NpyArray a = parse_npy(bytes, "g.npy");
      EXPECT_EQ(static_cast<int64_t>(a.data.size()), a.size() * a.item_size);
    } catch (const sh::Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 1000);
}

}  // namespace
}  // namespace sh::io
