// The .npy preamble and header dict.
//
// Layout (numpy/lib/format.py, format versions 1.0, 2.0 and 3.0):
//   "\x93NUMPY" major minor  header_len  header
// header_len is a little-endian uint16 in version 1.0 and a uint32 in 2.0 and 3.0 (3.0 only
// allows UTF-8 in the header). The header is a Python dict literal such as
//   {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }
// padded with spaces and ending in '\n'. We parse just the literal grammar numpy can emit
// (dicts, tuples, lists, strings, integers, True/False/None), which keeps garbage from ever
// reaching an allocation: every size is checked before it is used.
#include "npy_header.h"

#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>
#include <utility>

#include "sh/core/error.h"

namespace sh::io::detail {
namespace {

// A Python literal value, as much of one as npy headers need.
struct Literal {
  enum class Kind { kString, kInt, kBool, kNone, kTuple, kList, kDict };
  Kind kind = Kind::kNone;
  std::string text;  // kString
  int64_t number = 0;  // kInt
  bool flag = false;   // kBool
  std::vector<Literal> items;                       // kTuple, kList
  std::vector<std::pair<Literal, Literal>> entries;  // kDict
};

class LiteralParser {
 public:
  LiteralParser(std::string_view text, const std::string& where) : text_(text), where_(where) {}

  Literal parse_document() {
    Literal value = parse_value(0);
    skip_space();
    if (pos_ != text_.size()) fail("unexpected text after the header dict");
    return value;
  }

 private:
  // Real headers nest at most three deep (dict > list > tuple); garbage may nest without end.
  static constexpr int kMaxDepth = 16;

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(where_, "bad .npy header: " + what + " at header offset " + std::to_string(pos_));
  }

  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        ++pos_;
      } else {
        break;
      }
    }
  }

  bool at_end() const { return pos_ >= text_.size(); }
  char peek() const { return at_end() ? '\0' : text_[pos_]; }

  bool consume(char c) {
    skip_space();
    if (peek() == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  Literal parse_value(int depth) {
    if (depth > kMaxDepth) fail("nesting too deep");
    skip_space();
    if (at_end()) fail("unexpected end");
    const char c = peek();
    if (c == '{') return parse_dict(depth);
    if (c == '(') return parse_sequence(depth, ')', Literal::Kind::kTuple);
    if (c == '[') return parse_sequence(depth, ']', Literal::Kind::kList);
    if (c == '\'' || c == '"') return parse_string();
    if (c == '-' || c == '+' || (c >= '0' && c <= '9')) return parse_int();
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) return parse_name();
    fail(std::string("unexpected character '") + printable(c) + "'");
  }

  static std::string printable(char c) {
    if (c >= 0x20 && c < 0x7f) return std::string(1, c);
    char buf[8];
    std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(c));
    return buf;
  }

  Literal parse_dict(int depth) {
    Literal out;
    out.kind = Literal::Kind::kDict;
    ++pos_;  // '{'
    while (true) {
      if (consume('}')) return out;
      Literal key = parse_value(depth + 1);
      if (!consume(':')) fail("expected ':' in dict");
      Literal value = parse_value(depth + 1);
      out.entries.emplace_back(std::move(key), std::move(value));
      if (consume('}')) return out;
      if (!consume(',')) fail("expected ',' or '}' in dict");
    }
  }

  Literal parse_sequence(int depth, char close, Literal::Kind kind) {
    Literal out;
    out.kind = kind;
    ++pos_;  // '(' or '['
    while (true) {
      if (consume(close)) return out;
      out.items.push_back(parse_value(depth + 1));
      if (consume(close)) return out;
      if (!consume(',')) fail(std::string("expected ',' or '") + close + "'");
    }
  }

  Literal parse_string() {
    Literal out;
    out.kind = Literal::Kind::kString;
    const char quote = text_[pos_++];
    while (true) {
      if (at_end()) fail("unterminated string");
      const char c = text_[pos_++];
      if (c == quote) return out;
      if (c == '\\') {
        if (at_end()) fail("unterminated string");
        out.text.push_back(text_[pos_++]);  // dtype strings never need real escapes
      } else {
        out.text.push_back(c);
      }
    }
  }

  Literal parse_int() {
    Literal out;
    out.kind = Literal::Kind::kInt;
    bool negative = false;
    if (peek() == '-' || peek() == '+') negative = text_[pos_++] == '-';
    if (!(peek() >= '0' && peek() <= '9')) fail("expected a digit");
    uint64_t value = 0;
    while (peek() >= '0' && peek() <= '9') {
      const int digit = text_[pos_++] - '0';
      if (value > (std::numeric_limits<uint64_t>::max() - digit) / 10) fail("integer too large");
      value = value * 10 + digit;
    }
    // Python 2 wrote shapes as (3L, 4L).
    if (peek() == 'L' || peek() == 'l') ++pos_;
    if (value > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) fail("integer too large");
    out.number = negative ? -static_cast<int64_t>(value) : static_cast<int64_t>(value);
    return out;
  }

  Literal parse_name() {
    const std::size_t start = pos_;
    while ((peek() >= 'A' && peek() <= 'Z') || (peek() >= 'a' && peek() <= 'z')) ++pos_;
    const std::string_view name = text_.substr(start, pos_ - start);
    Literal out;
    if (name == "True" || name == "False") {
      out.kind = Literal::Kind::kBool;
      out.flag = name == "True";
    } else if (name == "None") {
      out.kind = Literal::Kind::kNone;
    } else {
      pos_ = start;
      fail("unknown name '" + std::string(name) + "'");
    }
    return out;
  }

  std::string_view text_;
  const std::string& where_;
  std::size_t pos_ = 0;
};

uint32_t read_le(const std::string& bytes, std::size_t at, int count) {
  uint32_t value = 0;
  for (int i = count - 1; i >= 0; --i) {
    value = (value << 8) | static_cast<unsigned char>(bytes[at + i]);
  }
  return value;
}

}  // namespace

bool is_object_descr(const std::string& descr) {
  std::string_view d = descr;
  if (!d.empty() && (d[0] == '|' || d[0] == '<' || d[0] == '>' || d[0] == '=')) d.remove_prefix(1);
  return d == "O" || d == "O8" || d == "O4";
}

NpyHeader parse_npy_header(const std::string& bytes, const std::string& where) {
  static const char kMagic[] = "\x93NUMPY";
  constexpr std::size_t kMagicLen = 6;
  if (bytes.size() < kMagicLen || std::memcmp(bytes.data(), kMagic, kMagicLen) != 0) {
    throw Error(where, "not a .npy array (bad magic, expected \\x93NUMPY)");
  }
  if (bytes.size() < kMagicLen + 2) throw Error(where, "truncated .npy preamble");
  const int major = static_cast<unsigned char>(bytes[6]);
  const int minor = static_cast<unsigned char>(bytes[7]);
  int len_bytes = 0;
  if (major == 1 && minor == 0) {
    len_bytes = 2;
  } else if ((major == 2 || major == 3) && minor == 0) {
    len_bytes = 4;
  } else {
    throw Error(where, "unsupported .npy format version " + std::to_string(major) + "." +
                           std::to_string(minor) + " (known: 1.0, 2.0, 3.0)");
  }
  const std::size_t preamble = kMagicLen + 2 + len_bytes;
  if (bytes.size() < preamble) throw Error(where, "truncated .npy preamble");
  const uint64_t header_len = read_le(bytes, kMagicLen + 2, len_bytes);
  if (bytes.size() - preamble < header_len) {
    throw Error(where, "truncated .npy header (needs " + std::to_string(header_len) +
                           " bytes, file has " + std::to_string(bytes.size() - preamble) + ")");
  }

  const std::string_view text(bytes.data() + preamble, static_cast<std::size_t>(header_len));
  const Literal dict = LiteralParser(text, where).parse_document();
  if (dict.kind != Literal::Kind::kDict) throw Error(where, "bad .npy header: not a dict");

  NpyHeader out;
  out.data_offset = preamble + static_cast<std::size_t>(header_len);
  bool have_descr = false, have_fortran = false, have_shape = false;
  for (const auto& [key, value] : dict.entries) {
    if (key.kind != Literal::Kind::kString) throw Error(where, "bad .npy header: non-string key");
    if (key.text == "descr") {
      have_descr = true;
      if (value.kind == Literal::Kind::kString) {
        out.descr = value.text;
      } else if (value.kind == Literal::Kind::kList) {
        out.descr_is_string = false;  // structured dtype
      } else {
        throw Error(where, "bad .npy header: 'descr' is not a string");
      }
    } else if (key.text == "fortran_order") {
      have_fortran = true;
      if (value.kind != Literal::Kind::kBool) {
        throw Error(where, "bad .npy header: 'fortran_order' is not True or False");
      }
      out.fortran_order = value.flag;
    } else if (key.text == "shape") {
      have_shape = true;
      if (value.kind != Literal::Kind::kTuple) throw Error(where, "bad .npy header: 'shape' is not a tuple");
      for (const Literal& extent : value.items) {
        if (extent.kind != Literal::Kind::kInt || extent.number < 0) {
          throw Error(where, "bad .npy header: 'shape' holds something other than a non-negative integer");
        }
        out.shape.push_back(extent.number);
      }
    } else {
      throw Error(where, "bad .npy header: unexpected key '" + key.text + "'");
    }
  }
  if (!have_descr) throw Error(where, "bad .npy header: no 'descr'");
  if (!have_fortran) throw Error(where, "bad .npy header: no 'fortran_order'");
  if (!have_shape) throw Error(where, "bad .npy header: no 'shape'");
  return out;
}

}  // namespace sh::io::detail
