// .npy arrays: dtypes, conversions, builders, parsing and serialising.
#include "sh/io/npy.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "npy_header.h"
#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::io {
namespace {

constexpr int kAlign = 64;  // numpy pads the preamble + header to a multiple of 64 bytes

int fixed_item_size(DType dtype) {
  switch (dtype) {
    case DType::kF4: return 4;
    case DType::kF8: return 8;
    case DType::kI4: return 4;
    case DType::kI8: return 8;
    case DType::kBool: return 1;
    case DType::kU1: return 1;
    case DType::kI1: return 1;
    case DType::kI2: return 2;
    case DType::kU2: return 2;
    case DType::kU4: return 4;
    case DType::kU8: return 8;
    case DType::kUnicode: return 0;  // depends on the string length
  }
  return 0;
}

struct DecodedDescr {
  DType dtype;
  int item_size;
};

DecodedDescr decode_descr(const std::string& descr, const std::string& where) {
  const std::string supported = " (supported: <f4 <f8 |i1 <i2 <i4 <i8 |u1 <u2 <u4 <u8 |b1 <U)";
  std::string body = descr;
  char order = '=';
  if (!body.empty() && (body[0] == '<' || body[0] == '>' || body[0] == '|' || body[0] == '=')) {
    order = body[0];
    body.erase(0, 1);
  }
  if (body.empty()) throw Error(where, "unknown dtype '" + descr + "'" + supported);
  const char kind = body[0];
  const std::string digits = body.substr(1);
  bool all_digits = !digits.empty() && digits.size() <= 9;
  for (char c : digits) all_digits = all_digits && c >= '0' && c <= '9';
  if (!all_digits) throw Error(where, "unknown dtype '" + descr + "'" + supported);
  const long count = std::stol(digits);

  DecodedDescr out{DType::kF8, 0};
  if (kind == 'f' && count == 4) out = {DType::kF4, 4};
  else if (kind == 'f' && count == 8) out = {DType::kF8, 8};
  else if (kind == 'i' && count == 4) out = {DType::kI4, 4};
  else if (kind == 'i' && count == 8) out = {DType::kI8, 8};
  else if (kind == 'b' && count == 1) out = {DType::kBool, 1};
  else if (kind == 'u' && count == 1) out = {DType::kU1, 1};
  else if (kind == 'i' && count == 1) out = {DType::kI1, 1};
  else if (kind == 'i' && count == 2) out = {DType::kI2, 2};
  else if (kind == 'u' && count == 2) out = {DType::kU2, 2};
  else if (kind == 'u' && count == 4) out = {DType::kU4, 4};  // SMPL-X 'f', 'kintree_table'
  else if (kind == 'u' && count == 8) out = {DType::kU8, 8};
  else if (kind == 'U') {
    // 4 bytes (one UTF-32 code unit) per character; the count fits easily (<= 9 digits).
    if (count > std::numeric_limits<int>::max() / 4) throw Error(where, "string dtype '" + descr + "' too long");
    // numpy never stores zero-width strings (np.array('') is <U1); a <U0 header is damage.
    if (count == 0) throw Error(where, "zero-width string dtype '" + descr + "'");
    out = {DType::kUnicode, static_cast<int>(4 * count)};
  } else {
    throw Error(where, "unknown dtype '" + descr + "'" + supported);
  }
  if (order == '>' && (out.item_size > 1 || kind == 'U')) {
    throw Error(where, "big-endian dtype '" + descr +
                           "' is not supported (save it little-endian, e.g. a.astype('<" +
                           body + "'))");
  }
  return out;
}

std::string where_or_default(const std::string& where) { return where.empty() ? "array" : where; }

// Product of the extents, or -1 if it overflows (garbage headers can claim anything).
int64_t checked_count(const std::vector<int64_t>& shape) {
  int64_t count = 1;
  for (int64_t extent : shape) {
    if (extent < 0) return -1;
    if (extent != 0 && count > std::numeric_limits<int64_t>::max() / extent) return -1;
    count *= extent;
  }
  return count;
}

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string out = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(shape[i]);
  }
  if (shape.size() == 1) out += ",";
  return out + ")";
}

template <typename T>
T load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

template <typename T>
void store(uint8_t* p, T value) {
  std::memcpy(p, &value, sizeof(T));
}

// Fortran order is C order of the reversed shape; walk the C-order output with an odometer
// and keep the Fortran offset of the current element up to date.
std::vector<uint8_t> fortran_to_c(const uint8_t* src, const std::vector<int64_t>& shape,
                                  int64_t count, int item_size) {
  std::vector<uint8_t> out(static_cast<std::size_t>(count) * item_size);
  if (count == 0) return out;
  const std::size_t n = shape.size();
  std::vector<int64_t> fstride(n);
  int64_t stride = 1;
  for (std::size_t k = 0; k < n; ++k) {
    fstride[k] = stride;
    stride *= shape[k];
  }
  std::vector<int64_t> index(n, 0);
  int64_t offset = 0;
  for (int64_t i = 0; i < count; ++i) {
    std::memcpy(out.data() + i * item_size, src + offset * item_size, item_size);
    for (std::size_t k = n; k-- > 0;) {
      ++index[k];
      offset += fstride[k];
      if (index[k] < shape[k]) break;
      offset -= fstride[k] * index[k];
      index[k] = 0;
    }
  }
  return out;
}

// UTF-8 <-> UTF-32. Malformed input becomes U+FFFD rather than an error: strings in npz files
// are labels (model names, genders), not data worth rejecting a file over.
std::vector<uint32_t> utf8_to_code_points(const std::string& s) {
  std::vector<uint32_t> out;
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int extra = 0;
    uint32_t cp = 0;
    if (c < 0x80) { cp = c; }
    else if ((c & 0xE0) == 0xC0) { cp = c & 0x1F; extra = 1; }
    else if ((c & 0xF0) == 0xE0) { cp = c & 0x0F; extra = 2; }
    else if ((c & 0xF8) == 0xF0) { cp = c & 0x07; extra = 3; }
    else { out.push_back(0xFFFD); ++i; continue; }
    bool ok = true;
    std::size_t j = 1;  // bytes of this sequence examined
    for (; j <= static_cast<std::size_t>(extra); ++j) {
      if (i + j >= s.size() || (static_cast<unsigned char>(s[i + j]) & 0xC0) != 0x80) {
        ok = false;
        break;
      }
      cp = (cp << 6) | (static_cast<unsigned char>(s[i + j]) & 0x3F);
    }
    if (!ok || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      out.push_back(0xFFFD);
      i += j;  // skip the bytes examined so far
      continue;
    }
    out.push_back(cp);
    i += 1 + extra;
  }
  return out;
}

void append_utf8(std::string& out, uint32_t cp) {
  if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) cp = 0xFFFD;
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

std::string element_string(const uint8_t* p, int item_size) {
  int chars = item_size / 4;
  while (chars > 0 && load<uint32_t>(p + 4 * (chars - 1)) == 0) --chars;  // numpy strips trailing NULs
  std::string out;
  for (int c = 0; c < chars; ++c) append_utf8(out, load<uint32_t>(p + 4 * c));
  return out;
}

// Stores one double as the given numeric dtype; integers must be finite and in range.
void store_value(uint8_t* p, DType dtype, double v) {
  auto to_int = [&](double lo, double hi) {
    if (!std::isfinite(v) || v < lo || v > hi) {
      throw std::invalid_argument("value " + std::to_string(v) + " does not fit dtype " +
                                  dtype_descr(dtype));
    }
    return std::llround(v);
  };
  switch (dtype) {
    case DType::kF4: store<float>(p, static_cast<float>(v)); break;
    case DType::kF8: store<double>(p, v); break;
    case DType::kI4: store<int32_t>(p, static_cast<int32_t>(to_int(-2147483648.0, 2147483647.0))); break;
    case DType::kI8: store<int64_t>(p, static_cast<int64_t>(to_int(-9.2233720368547748e18, 9.2233720368547748e18))); break;
    case DType::kBool: *p = (v != 0.0) ? 1 : 0; break;
    case DType::kU1: *p = static_cast<uint8_t>(to_int(0.0, 255.0)); break;
    case DType::kI1: store<int8_t>(p, static_cast<int8_t>(to_int(-128.0, 127.0))); break;
    case DType::kI2: store<int16_t>(p, static_cast<int16_t>(to_int(-32768.0, 32767.0))); break;
    case DType::kU2: store<uint16_t>(p, static_cast<uint16_t>(to_int(0.0, 65535.0))); break;
    case DType::kU4: store<uint32_t>(p, static_cast<uint32_t>(to_int(0.0, 4294967295.0))); break;
    case DType::kU8:
      // llround is signed: values at or above 2^63 go through the unsigned conversion directly.
      if (std::isfinite(v) && v >= 9.2233720368547758e18 && v < 1.8446744073709552e19) {
        store<uint64_t>(p, static_cast<uint64_t>(v));
      } else {
        store<uint64_t>(p, static_cast<uint64_t>(to_int(0.0, 9.2233720368547748e18)));
      }
      break;
    case DType::kUnicode: throw std::invalid_argument("numeric value for a <U array (use make_string)");
  }
}

}  // namespace

const char* dtype_descr(DType dtype) {
  switch (dtype) {
    case DType::kF4: return "<f4";
    case DType::kF8: return "<f8";
    case DType::kI4: return "<i4";
    case DType::kI8: return "<i8";
    case DType::kBool: return "|b1";
    case DType::kU1: return "|u1";
    case DType::kI1: return "|i1";
    case DType::kI2: return "<i2";
    case DType::kU2: return "<u2";
    case DType::kU4: return "<u4";
    case DType::kU8: return "<u8";
    case DType::kUnicode: return "<U";
  }
  return "?";
}

int64_t NpyArray::size() const {
  int64_t count = 1;
  for (int64_t extent : shape) count *= extent;
  return count;
}

std::vector<double> NpyArray::to_doubles() const {
  const std::string src = where_or_default(where);
  if (dtype == DType::kUnicode) throw Error(src, "holds strings (<U), expected numbers");
  const int64_t n = size();
  if (item_size != fixed_item_size(dtype) ||
      static_cast<int64_t>(data.size()) != n * item_size) {
    throw Error(src, "array data does not match its dtype and shape");
  }
  std::vector<double> out(static_cast<std::size_t>(n));
  const uint8_t* p = data.data();
  for (int64_t i = 0; i < n; ++i, p += item_size) {
    switch (dtype) {
      case DType::kF4: out[i] = load<float>(p); break;
      case DType::kF8: out[i] = load<double>(p); break;
      case DType::kI4: out[i] = load<int32_t>(p); break;
      case DType::kI8: out[i] = static_cast<double>(load<int64_t>(p)); break;
      case DType::kBool: out[i] = *p != 0 ? 1.0 : 0.0; break;
      case DType::kU1: out[i] = *p; break;
      case DType::kI1: out[i] = load<int8_t>(p); break;
      case DType::kI2: out[i] = load<int16_t>(p); break;
      case DType::kU2: out[i] = load<uint16_t>(p); break;
      case DType::kU4: out[i] = load<uint32_t>(p); break;
      case DType::kU8: out[i] = static_cast<double>(load<uint64_t>(p)); break;
      case DType::kUnicode: break;
    }
  }
  return out;
}

motion::RowMatrixXd NpyArray::to_matrix() const {
  if (ndim() > 2) {
    throw Error(where_or_default(where),
                "has shape " + shape_text(shape) + ", expected at most 2 dimensions");
  }
  const std::vector<double> values = to_doubles();
  const Eigen::Index rows = ndim() == 2 ? shape[0] : 1;
  const Eigen::Index cols = ndim() == 2 ? shape[1] : (ndim() == 1 ? shape[0] : 1);
  motion::RowMatrixXd m(rows, cols);
  if (!values.empty()) std::memcpy(m.data(), values.data(), values.size() * sizeof(double));
  return m;
}

double NpyArray::to_scalar() const {
  if (size() != 1) {
    throw Error(where_or_default(where),
                "has shape " + shape_text(shape) + ", expected a single value");
  }
  return to_doubles()[0];
}

std::string NpyArray::to_string() const {
  if (dtype != DType::kUnicode) {
    throw Error(where_or_default(where), std::string("holds ") + dtype_descr(dtype) + ", expected a string (<U)");
  }
  if (size() < 1 || item_size <= 0 ||
      static_cast<int64_t>(data.size()) < static_cast<int64_t>(item_size)) {
    return std::string();
  }
  return element_string(data.data(), item_size);
}

std::vector<std::string> NpyArray::to_strings() const {
  if (dtype != DType::kUnicode) {
    throw Error(where_or_default(where), std::string("holds ") + dtype_descr(dtype) + ", expected strings (<U)");
  }
  const int64_t n = size();
  std::vector<std::string> out;
  if (item_size <= 0 || static_cast<int64_t>(data.size()) != n * item_size) {
    throw Error(where_or_default(where), "array data does not match its dtype and shape");
  }
  out.reserve(static_cast<std::size_t>(n));
  for (int64_t i = 0; i < n; ++i) out.push_back(element_string(data.data() + i * item_size, item_size));
  return out;
}

NpyArray make_array(const std::vector<double>& values, std::vector<int64_t> shape, DType dtype) {
  if (dtype == DType::kUnicode) throw std::invalid_argument("make_array: use make_string for <U arrays");
  const int64_t count = checked_count(shape);
  if (count < 0 || count != static_cast<int64_t>(values.size())) {
    throw std::invalid_argument("make_array: " + std::to_string(values.size()) +
                                " values do not fill shape " + shape_text(shape));
  }
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.item_size = fixed_item_size(dtype);
  a.data.resize(static_cast<std::size_t>(count) * a.item_size);
  for (int64_t i = 0; i < count; ++i) store_value(a.data.data() + i * a.item_size, dtype, values[i]);
  return a;
}

NpyArray make_array(const motion::RowMatrixXd& m, DType dtype) {
  std::vector<double> values(m.data(), m.data() + m.size());  // row-major = C order
  return make_array(values, {static_cast<int64_t>(m.rows()), static_cast<int64_t>(m.cols())}, dtype);
}

NpyArray make_vector(const std::vector<double>& v, DType dtype) {
  return make_array(v, {static_cast<int64_t>(v.size())}, dtype);
}

NpyArray make_scalar(double value, DType dtype) { return make_array({value}, {}, dtype); }

NpyArray make_string(const std::string& utf8) {
  const std::vector<uint32_t> cps = utf8_to_code_points(utf8);
  NpyArray a;
  a.dtype = DType::kUnicode;
  // numpy never makes a zero-width string dtype: np.array('') is <U1.
  const std::size_t chars = cps.empty() ? 1 : cps.size();
  a.item_size = static_cast<int>(4 * chars);
  a.data.assign(4 * chars, 0);
  for (std::size_t i = 0; i < cps.size(); ++i) store<uint32_t>(a.data.data() + 4 * i, cps[i]);
  return a;
}

NpyArray make_string_array(const std::vector<std::string>& utf8) {
  std::vector<std::vector<uint32_t>> cps;
  std::size_t chars = 1;
  for (const std::string& s : utf8) {
    cps.push_back(utf8_to_code_points(s));
    chars = std::max(chars, cps.back().size());
  }
  NpyArray a;
  a.dtype = DType::kUnicode;
  a.shape = {static_cast<int64_t>(utf8.size())};
  a.item_size = static_cast<int>(4 * chars);
  a.data.assign(utf8.size() * 4 * chars, 0);
  for (std::size_t i = 0; i < cps.size(); ++i)
    for (std::size_t c = 0; c < cps[i].size(); ++c) store<uint32_t>(a.data.data() + 4 * (i * chars + c), cps[i][c]);
  return a;
}

NpyArray parse_npy(const std::string& bytes, const std::string& where) {
  const detail::NpyHeader header = detail::parse_npy_header(bytes, where);
  if (!header.descr_is_string) throw Error(where, "structured dtypes (record arrays) are not supported");
  if (detail::is_object_descr(header.descr)) {
    throw Error(where, "holds pickled Python objects (dtype '" + header.descr +
                           "'), which cannot be read without Python");
  }
  const DecodedDescr d = decode_descr(header.descr, where);
  const int64_t count = checked_count(header.shape);
  const std::size_t available = bytes.size() - header.data_offset;
  if (count < 0 || (d.item_size > 0 && count > static_cast<int64_t>(available / d.item_size))) {
    throw Error(where, "data shorter than the shape says: shape " + shape_text(header.shape) +
                           " of " + header.descr + " needs more than the " +
                           std::to_string(available) + " bytes present");
  }
  NpyArray a;
  a.dtype = d.dtype;
  a.item_size = d.item_size;
  a.shape = header.shape;
  a.where = where;
  const auto* src = reinterpret_cast<const uint8_t*>(bytes.data()) + header.data_offset;
  const std::size_t nbytes = static_cast<std::size_t>(count) * d.item_size;
  if (header.fortran_order && header.shape.size() > 1 && d.item_size > 0) {
    a.data = fortran_to_c(src, header.shape, count, d.item_size);
  } else {
    a.data.assign(src, src + nbytes);
  }
  return a;
}

std::string serialize_npy(const NpyArray& array) {
  const int64_t count = checked_count(array.shape);
  if (count < 0) throw std::invalid_argument("serialize_npy: bad shape " + shape_text(array.shape));
  if (array.dtype == DType::kUnicode) {
    if (array.item_size <= 0 || array.item_size % 4 != 0) {
      throw std::invalid_argument("serialize_npy: <U item size must be a positive multiple of 4");
    }
  } else if (array.item_size != fixed_item_size(array.dtype)) {
    throw std::invalid_argument(std::string("serialize_npy: item size ") + std::to_string(array.item_size) +
                                " does not match dtype " + dtype_descr(array.dtype));
  }
  if (static_cast<int64_t>(array.data.size()) != count * array.item_size) {
    throw std::invalid_argument("serialize_npy: " + std::to_string(array.data.size()) +
                                " data bytes for shape " + shape_text(array.shape));
  }

  std::string descr = dtype_descr(array.dtype);
  if (array.dtype == DType::kUnicode) descr += std::to_string(array.item_size / 4);
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " +
                       shape_text(array.shape) + ", }";
  // Version 1.0 holds headers up to 65535 bytes; longer ones (shapes of many dimensions) need 2.0.
  int len_bytes = 2;
  std::size_t padded = 0;
  for (;;) {
    const std::size_t preamble = 8 + len_bytes;
    const std::size_t unpadded = preamble + header.size() + 1;  // + '\n'
    padded = (unpadded + kAlign - 1) / kAlign * kAlign - preamble;
    if (len_bytes == 2 && padded > 65535) {
      len_bytes = 4;
      continue;
    }
    break;
  }
  header.append(padded - header.size() - 1, ' ');
  header.push_back('\n');

  std::string out;
  out.reserve(8 + len_bytes + header.size() + array.data.size());
  out.append("\x93NUMPY", 6);
  out.push_back(static_cast<char>(len_bytes == 2 ? 1 : 2));
  out.push_back('\0');
  for (int i = 0; i < len_bytes; ++i) out.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xFF));
  out += header;
  out.append(reinterpret_cast<const char*>(array.data.data()), array.data.size());
  return out;
}

NpyArray read_npy(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  if (bytes.empty()) throw Error(path.string(), "empty file (expected a .npy array)");
  return parse_npy(bytes, path.string());
}

void write_npy(const std::filesystem::path& path, const NpyArray& array) {
  write_file_atomic(path, serialize_npy(array));
}

void require_shape(const NpyArray& array, const std::vector<int64_t>& shape,
                   const std::string& where, const std::string& key) {
  bool ok = array.shape.size() == shape.size();
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == array.shape[i];
  if (ok) return;
  std::string expected = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) expected += ", ";
    expected += shape[i] < 0 ? "any" : std::to_string(shape[i]);
  }
  if (shape.size() == 1) expected += ",";
  expected += ")";
  throw Error(where, "array '" + key + "' has shape " + shape_text(array.shape) + ", expected " + expected);
}

}  // namespace sh::io
