// The .npy preamble (magic, version, header length) and its Python-literal header dict, parsed
// on their own so the npz reader can look at a member's dtype (and skip pickled objects) before
// decoding its data. Private to lib/io.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sh::io::detail {

struct NpyHeader {
  std::string descr;          // e.g. "<f4"; empty when descr_is_string is false
  bool descr_is_string = true;  // false for structured dtypes (descr is a list)
  bool fortran_order = false;
  std::vector<int64_t> shape;
  std::size_t data_offset = 0;  // where the array data starts in the bytes
};

// Throws sh::Error(where, ...) for a bad magic, an unknown version, a truncated preamble or a
// header that is not the dict numpy writes.
NpyHeader parse_npy_header(const std::string& bytes, const std::string& where);

// "|O", "|O8", "O": pickled Python objects.
bool is_object_descr(const std::string& descr);

}  // namespace sh::io::detail
