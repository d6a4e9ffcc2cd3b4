// BVH text to BvhMotion. One pass over the bytes: a small lexer for the HIERARCHY (with an
// explicit stack instead of recursion, so no file can overflow ours) and a from_chars loop over
// the MOTION rows, which are most of the file.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/bvh.h"

namespace sh::io {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }
bool is_newline(char c) { return c == '\n' || c == '\r'; }
bool is_space(char c) { return is_blank(c) || is_newline(c); }

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

// Length of the valid UTF-8 sequence starting at s[i], or 0.
size_t utf8_length(std::string_view s, size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  const size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return 0;
  }
  return n;
}

// A token as it can appear in a message: quoted, at most 40 bytes, control bytes and broken
// UTF-8 (a corrupt file's) as '?', so messages stay printable text.
std::string shown(std::string_view token) {
  std::string out = "'";
  size_t i = 0;
  while (i < token.size() && i < 40) {
    const size_t n = utf8_length(token, i);
    const auto c = static_cast<unsigned char>(token[i]);
    if (n == 0 || (n == 1 && (c < 0x20 || c == 0x7F))) {
      out += '?';
      ++i;
    } else {
      out.append(token.substr(i, n));
      i += n;
    }
  }
  if (i < token.size()) out += "...";
  return out + "'";
}

// Parses the whole of `s` as a finite double; from_chars plus the leading '+' it refuses.
bool parse_double(std::string_view s, double* out) {
  if (!s.empty() && s[0] == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s[0] == '+' || s[0] == '-')) return false;
  }
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*out);
}

class Parser {
 public:
  Parser(const std::string& text, const std::string& where)
      : p_(text.data()), end_(text.data() + text.size()), where_(where) {
    // A UTF-8 byte order mark, as some Windows tools write.
    if (end_ - p_ >= 3 && static_cast<unsigned char>(p_[0]) == 0xEF &&
        static_cast<unsigned char>(p_[1]) == 0xBB && static_cast<unsigned char>(p_[2]) == 0xBF) {
      p_ += 3;
    }
  }

  BvhMotion parse() {
    parse_hierarchy();
    name_end_sites();
    parse_motion();
    return std::move(bvh_);
  }

 private:
  struct OpenBlock {
    int joint;
    long long line;
    bool has_offset = false;
    bool has_channels = false;
  };

  [[noreturn]] void fail(long long line, const std::string& problem) const {
    throw Error(where_, "line " + std::to_string(line) + ": " + problem);
  }

  // --- lexer ------------------------------------------------------------------------------

  // Consumes one line ending (LF, CRLF or a lone CR) at p_.
  void consume_newline() {
    if (*p_ == '\r' && p_ + 1 < end_ && p_[1] == '\n') ++p_;
    ++p_;
    ++line_;
  }
  void skip_space() {
    while (p_ < end_ && is_space(*p_)) {
      if (is_newline(*p_)) {
        consume_newline();
      } else {
        ++p_;
      }
    }
  }
  void skip_blanks() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
  }
  bool at_line_end() {
    skip_blanks();
    return p_ >= end_ || is_newline(*p_);
  }
  std::string_view word() {
    const char* start = p_;
    while (p_ < end_ && !is_space(*p_)) ++p_;
    return std::string_view(start, static_cast<size_t>(p_ - start));
  }
  // The next token, crossing lines; empty at the end of the text.
  std::string_view next() {
    skip_space();
    return word();
  }
  // The next token on the current line; empty if the line has no more.
  std::string_view next_on_line() { return at_line_end() ? std::string_view() : word(); }

  std::string_view expect_token(const char* what) {
    const std::string_view t = next();
    if (t.empty()) fail(line_, std::string("file ends where ") + what + " was expected");
    return t;
  }
  double expect_number(const char* what) {
    const std::string_view t = expect_token(what);
    double v = 0;
    if (!parse_double(t, &v)) fail(line_, std::string(what) + " " + shown(t) + " is not a finite number");
    return v;
  }
  // "Label:" "value", also written "Label :" or "Label:value"; `label` has no colon.
  std::string_view labelled_value(std::string_view first, std::string_view label, const char* what) {
    if (!istarts_with(first, label)) fail(line_, std::string("expected '") + what + "', found " + shown(first));
    std::string_view rest = first.substr(label.size());
    if (rest.empty()) rest = next_on_line();
    if (rest.empty() || rest[0] != ':') fail(line_, std::string("expected '") + what + "', found " + shown(first));
    rest.remove_prefix(1);
    if (rest.empty()) rest = next_on_line();
    if (rest.empty()) fail(line_, std::string("'") + what + "' has no value");
    return rest;
  }

  // --- HIERARCHY --------------------------------------------------------------------------

  void open_joint(std::string_view keyword, std::vector<OpenBlock>* stack) {
    const long long line = line_;
    // The name is the rest of the line ("{" may close it, as some writers put it there).
    std::string name;
    bool brace_on_line = false;
    for (std::string_view t = next_on_line(); !t.empty(); t = next_on_line()) {
      if (t == "{" && at_line_end()) {
        brace_on_line = true;
        break;
      }
      if (!name.empty()) name += ' ';
      name.append(t);
    }
    if (name.empty()) fail(line, std::string(keyword) + " without a name");
    const auto [it, inserted] = names_.emplace(name, line);
    if (!inserted) {
      fail(line, "duplicate joint name " + shown(name) + " (first at line " + std::to_string(it->second) + ")");
    }
    add_block(line, std::move(name), false, brace_on_line, stack);
  }

  void add_block(long long line, std::string name, bool end_site, bool brace_seen, std::vector<OpenBlock>* stack) {
    if (static_cast<int>(stack->size()) >= kBvhMaxDepth) {
      fail(line, "joints nested deeper than " + std::to_string(kBvhMaxDepth));
    }
    if (!brace_seen) {
      const std::string_view brace = expect_token("'{'");
      if (brace != "{") fail(line_, "expected '{' after " + shown(name) + ", found " + shown(brace));
    }
    BvhJoint joint;
    joint.name = std::move(name);
    joint.parent = stack->empty() ? -1 : stack->back().joint;
    joint.end_site = end_site;
    joint.first_channel = num_channels_;
    bvh_.joints.push_back(std::move(joint));
    stack->push_back(OpenBlock{static_cast<int>(bvh_.joints.size()) - 1, line});
  }

  void read_channels(OpenBlock* block) {
    const long long line = line_;
    BvhJoint& joint = bvh_.joints[static_cast<size_t>(block->joint)];
    if (joint.end_site) fail(line, block_name(*block) + " has CHANNELS");
    if (block->has_channels) fail(line, "second CHANNELS in " + shown(joint.name));
    block->has_channels = true;
    const std::string_view count_token = next_on_line();
    int count = 0;
    const auto [ptr, ec] = std::from_chars(count_token.data(), count_token.data() + count_token.size(), count);
    if (count_token.empty() || ec != std::errc() || ptr != count_token.data() + count_token.size()) {
      fail(line, "CHANNELS of " + shown(joint.name) + " has no count (found " + shown(count_token) + ")");
    }
    if (count < 1 || count > 6) {
      fail(line, "CHANNELS count " + std::to_string(count) + " of " + shown(joint.name) + " is not 1..6");
    }
    static const char* const kNames[] = {"Xposition", "Yposition", "Zposition",
                                         "Xrotation", "Yrotation", "Zrotation"};
    for (std::string_view t = next_on_line(); !t.empty(); t = next_on_line()) {
      int code = -1;
      for (int k = 0; k < 6; ++k) {
        if (iequals(t, kNames[k])) code = k;
      }
      if (code < 0) fail(line, "unknown channel " + shown(t) + " in " + shown(joint.name));
      const auto channel = static_cast<BvhChannel>(code);
      for (BvhChannel c : joint.channels) {
        if (c == channel) fail(line, "channel " + shown(t) + " repeated in " + shown(joint.name));
      }
      joint.channels.push_back(channel);
    }
    if (static_cast<int>(joint.channels.size()) != count) {
      fail(line, "CHANNELS " + std::to_string(count) + " of " + shown(joint.name) + " names " +
                     std::to_string(joint.channels.size()) + " channels");
    }
    joint.first_channel = num_channels_;
    num_channels_ += count;
  }

  void read_offset(OpenBlock* block) {
    BvhJoint& joint = bvh_.joints[static_cast<size_t>(block->joint)];
    if (block->has_offset) fail(line_, "second OFFSET in " + shown(joint.name));
    block->has_offset = true;
    for (int k = 0; k < 3; ++k) joint.offset(k) = expect_number("OFFSET value");
  }

  // "'Chest'", or "End Site of 'Chest'" (End Sites are named only after parsing).
  std::string block_name(const OpenBlock& block) const {
    const BvhJoint& joint = bvh_.joints[static_cast<size_t>(block.joint)];
    if (!joint.end_site) return shown(joint.name);
    return "End Site of " + shown(bvh_.joints[static_cast<size_t>(joint.parent)].name);
  }

  void close_block(const OpenBlock& block) {
    const BvhJoint& joint = bvh_.joints[static_cast<size_t>(block.joint)];
    const std::string what = block_name(block);
    if (!block.has_offset) fail(line_, what + " (from line " + std::to_string(block.line) + ") has no OFFSET");
    if (!joint.end_site && !block.has_channels) {
      fail(line_, what + " (from line " + std::to_string(block.line) + ") has no CHANNELS");
    }
  }

  void parse_hierarchy() {
    skip_space();
    const std::string_view first = word();
    if (first.empty()) fail(line_, "empty file (expected HIERARCHY)");
    if (!iequals(first, "HIERARCHY")) fail(line_, "expected HIERARCHY, found " + shown(first));
    std::vector<OpenBlock> stack;
    for (;;) {
      const std::string_view t = next();
      if (t.empty()) {
        if (!stack.empty()) {
          fail(line_, "unbalanced braces: the block of " +
                          block_name(stack.back()) +
                          " opened at line " + std::to_string(stack.back().line) + " is not closed");
        }
        fail(line_, bvh_.joints.empty() ? "no ROOT in HIERARCHY" : "no MOTION section");
      }
      if (stack.empty()) {
        if (iequals(t, "ROOT")) {
          open_joint("ROOT", &stack);
        } else if (iequals(t, "MOTION")) {
          if (bvh_.joints.empty()) fail(line_, "MOTION before any ROOT");
          return;
        } else if (t == "}") {
          fail(line_, "unbalanced braces: '}' with no open block");
        } else {
          fail(line_, "expected ROOT or MOTION, found " + shown(t));
        }
        continue;
      }
      OpenBlock& block = stack.back();
      const bool in_end_site = bvh_.joints[static_cast<size_t>(block.joint)].end_site;
      if (iequals(t, "OFFSET")) {
        read_offset(&block);
      } else if (iequals(t, "CHANNELS")) {
        read_channels(&block);
      } else if (t == "}") {
        close_block(block);
        stack.pop_back();
      } else if (iequals(t, "JOINT") || iequals(t, "End")) {
        if (in_end_site) fail(line_, block_name(block) + " has a child");
        if (iequals(t, "JOINT")) {
          open_joint("JOINT", &stack);
        } else {
          const long long line = line_;
          const std::string_view site = expect_token("'Site'");
          if (!iequals(site, "Site")) fail(line_, "expected 'End Site', found 'End' " + shown(site));
          // Named after parsing, once every real joint name is known.
          add_block(line, std::string(), true, false, &stack);
        }
      } else if (iequals(t, "ROOT")) {
        fail(line_, "ROOT inside the block of " + block_name(block) +
                        " (unbalanced braces?)");
      } else if (iequals(t, "MOTION")) {
        fail(line_, "unbalanced braces: MOTION while the block of " +
                        block_name(block) + " opened at line " +
                        std::to_string(block.line) + " is not closed");
      } else {
        fail(line_, "unexpected " + shown(t) + " in the block of " +
                        block_name(block));
      }
    }
  }

  void name_end_sites() {
    std::unordered_set<std::string> taken;
    for (const auto& entry : names_) taken.insert(entry.first);
    for (BvhJoint& joint : bvh_.joints) {
      if (!joint.end_site) continue;
      const std::string base = bvh_.joints[static_cast<size_t>(joint.parent)].name + "_End";
      std::string name = base;
      for (int k = 2; taken.count(name) != 0; ++k) name = base + std::to_string(k);
      taken.insert(name);
      joint.name = std::move(name);
    }
  }

  // --- MOTION -----------------------------------------------------------------------------

  void parse_motion() {
    const std::string_view frames_word = expect_token("'Frames:'");
    const long long frames_line = line_;
    const std::string_view frames_token = labelled_value(frames_word, "Frames", "Frames:");
    long long frames = -1;
    const auto [ptr, ec] =
        std::from_chars(frames_token.data(), frames_token.data() + frames_token.size(), frames);
    if (ec != std::errc() || ptr != frames_token.data() + frames_token.size() || frames < 0) {
      fail(frames_line, "Frames: " + shown(frames_token) + " is not a frame count");
    }
    const std::string_view frame_word = expect_token("'Frame Time:'");
    if (!iequals(frame_word, "Frame")) fail(line_, "expected 'Frame Time:', found " + shown(frame_word));
    const std::string_view time_token =
        labelled_value(next_on_line(), "Time", "Frame Time:");
    double frame_time = 0;
    if (!parse_double(time_token, &frame_time) || frame_time <= 0) {
      fail(line_, "Frame Time " + shown(time_token) + " is not a positive number");
    }
    bvh_.frame_time = frame_time;
    if (!at_line_end()) fail(line_, "unexpected " + shown(word()) + " after Frame Time");

    const long long channels = num_channels_;
    // Every value takes at least one byte and a separator, so no more rows than this can follow:
    // allocating for them (not for what Frames claims) keeps a corrupt count from exhausting memory.
    const auto remaining = static_cast<long long>(end_ - p_);
    const long long capacity = std::min(frames, (remaining + 1) / (2 * channels));
    bvh_.values.resize(static_cast<Eigen::Index>(capacity), static_cast<Eigen::Index>(channels));
    std::vector<double> scratch(static_cast<size_t>(channels));
    long long row = 0;
    for (;;) {
      skip_space();
      if (p_ >= end_) break;
      if (row == frames) {
        fail(line_, "more frame rows than Frames: " + std::to_string(frames) + " (line " +
                        std::to_string(frames_line) + ")");
      }
      // Into a scratch row first: a short last row can lie beyond `capacity`, which only
      // counts complete rows.
      read_row(row, channels, scratch.data());
      if (row == capacity) fail(line_, "more frame rows than the file can hold");  // not reached
      std::copy(scratch.begin(), scratch.end(), bvh_.values.data() + row * channels);
      ++row;
    }
    if (row < frames) {
      fail(line_, "file ends after " + std::to_string(row) + " of " + std::to_string(frames) +
                      " frames (Frames: at line " + std::to_string(frames_line) + "; truncated file?)");
    }
  }

  void read_row(long long row, long long channels, double* out) {
    long long count = 0;
    for (;;) {
      while (p_ < end_ && is_blank(*p_)) ++p_;
      if (p_ >= end_ || is_newline(*p_)) break;
      const char* start = p_;
      while (p_ < end_ && !is_space(*p_)) ++p_;
      const std::string_view token(start, static_cast<size_t>(p_ - start));
      if (count == channels) {
        fail(line_, "frame " + std::to_string(row) + " has more than " + std::to_string(channels) +
                        " values (the hierarchy's channels)");
      }
      double v = 0;
      if (!parse_double(token, &v)) {
        fail(line_, "value " + std::to_string(count) + " of frame " + std::to_string(row) + ", " +
                        shown(token) + ", is not a finite number");
      }
      out[count++] = v;
    }
    if (count < channels) {
      fail(line_, "frame " + std::to_string(row) + " has " + std::to_string(count) + " values, expected " +
                      std::to_string(channels) + " (the hierarchy's channels)");
    }
  }

  const char* p_;
  const char* end_;
  const std::string& where_;
  long long line_ = 1;  // long: a file of over 2^31 lines is big but not impossible
  int num_channels_ = 0;
  std::unordered_map<std::string, long long> names_;  // real joint name -> line
  BvhMotion bvh_;
};

}  // namespace

BvhMotion parse_bvh(const std::string& text, const std::string& where) { return Parser(text, where).parse(); }

BvhMotion read_bvh(const std::filesystem::path& path) { return parse_bvh(read_file(path), path.string()); }

}  // namespace sh::io
