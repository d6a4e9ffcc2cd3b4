// numpy .npy arrays and .npz archives (zip, stored or deflated members), read and written.
//
// Supported dtypes: <f4 <f8, signed |i1 <i2 <i4 <i8, unsigned |u1 <u2 <u4 <u8, |b1 and <U
// (unicode strings, read as UTF-8). <u8 values above 2^53 lose precision in to_doubles().
// Fortran-order arrays are transposed to C order on read. Members holding pickled objects
// ('|O') are skipped with a warning (SMPL-X files keep name->index dicts that way). Every
// error is an sh::Error naming the file (and the member, as "file.npz[member]").
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sh/motion/types.h"

namespace sh::io {

enum class DType { kF4, kF8, kI4, kI8, kBool, kU1, kUnicode, kI1, kI2, kU2, kU4, kU8 };
const char* dtype_descr(DType dtype);  // "<f4", ..., "<U" (length appended when written)

struct NpyArray {
  DType dtype = DType::kF8;
  std::vector<int64_t> shape;  // empty = scalar
  std::vector<uint8_t> data;   // C order, little-endian, item_size() bytes per element
  int item_size = 8;           // bytes per element (<U: 4 * characters)
  // Names the source in conversion errors ("file.npz[key]"); set by the readers, empty for
  // arrays built in memory.
  std::string where;

  int64_t size() const;  // number of elements (1 for a scalar)
  int ndim() const { return static_cast<int>(shape.size()); }

  // Numeric values converted to double (any numeric dtype; throws for strings).
  std::vector<double> to_doubles() const;
  // 2-D (or 1-D as one row; 0-D as 1 x 1) numeric array as a matrix.
  motion::RowMatrixXd to_matrix() const;
  double to_scalar() const;  // requires size() == 1
  // <U scalar (or first element) as UTF-8, trailing NULs dropped (as numpy does).
  std::string to_string() const;
  // Every element of a <U array as UTF-8, in C order.
  std::vector<std::string> to_strings() const;
};

// Builders for writing.
NpyArray make_array(const motion::RowMatrixXd& m, DType dtype = DType::kF4);
NpyArray make_vector(const std::vector<double>& v, DType dtype = DType::kF4);
NpyArray make_array(const std::vector<double>& values, std::vector<int64_t> shape,
                    DType dtype = DType::kF4);
NpyArray make_scalar(double value, DType dtype = DType::kI4);
NpyArray make_string(const std::string& utf8);
NpyArray make_string_array(const std::vector<std::string>& utf8);  // 1-D <U, the longest's width

using NpzMembers = std::map<std::string, NpyArray>;

struct NpzFile {
  NpzMembers members;                 // key without ".npy"
  std::vector<std::string> warnings;  // e.g. skipped object members
  // The member or an sh::Error "<path>: missing array 'key'".
  const NpyArray& at(const std::string& key) const;
  bool has(const std::string& key) const { return members.count(key) != 0; }
  std::string path;
};

// Parses .npy bytes; `where` names the source in errors.
NpyArray parse_npy(const std::string& bytes, const std::string& where);
std::string serialize_npy(const NpyArray& array);

NpyArray read_npy(const std::filesystem::path& path);
void write_npy(const std::filesystem::path& path, const NpyArray& array);  // atomic
NpzFile read_npz(const std::filesystem::path& path);
// Atomic; compressed = np.savez_compressed (deflate), otherwise np.savez (stored).
void write_npz(const std::filesystem::path& path, const NpzMembers& members, bool compressed = true);

// Checks that an array has the given shape; -1 in `shape` matches any extent.
// Throws sh::Error "<where>: array 'key' has shape (a, b), expected (any, 165)".
void require_shape(const NpyArray& array, const std::vector<int64_t>& shape,
                   const std::string& where, const std::string& key);

}  // namespace sh::io
