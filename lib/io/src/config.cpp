// Job configs: YAML or JSON into nlohmann::json, overrides, merging, atomic writing.
//
// YAML plain scalars are typed by the YAML 1.2 core schema (true/false, null/~, integers,
// floats including 1e-5 and .inf), not YAML 1.1's (where "no" is false and "1e-5" a string):
// configs written by hand should mean what they look like. Quoted scalars stay strings.
#include "sh/io/config.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <regex>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::io {
namespace {

using nlohmann::json;

constexpr int kMaxDepth = 200;  // aliases can make a YAML graph that never ends

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_null_word(const std::string& s) { return s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL"; }

bool parse_bool_word(const std::string& s, bool& value) {
  if (s == "true" || s == "True" || s == "TRUE") { value = true; return true; }
  if (s == "false" || s == "False" || s == "FALSE") { value = false; return true; }
  return false;
}

bool parse_int_word(const std::string& s, json& out) {
  static const std::regex decimal("[-+]?[0-9]+");
  static const std::regex octal("0o[0-7]+");
  static const std::regex hex("0x[0-9a-fA-F]+");
  int base = 10;
  std::string digits = s;
  if (std::regex_match(s, octal)) { base = 8; digits = s.substr(2); }
  else if (std::regex_match(s, hex)) { base = 16; digits = s.substr(2); }
  else if (!std::regex_match(s, decimal)) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(digits.c_str(), &end, base);
  if (errno == ERANGE) {
    out = std::strtod(s.c_str(), nullptr);  // too big for int64: keep the magnitude
  } else {
    out = static_cast<int64_t>(v);
  }
  return true;
}

bool parse_float_word(const std::string& s, json& out) {
  static const std::regex number("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  const std::string l = lower(s);
  if (l == ".inf" || l == "+.inf") { out = std::numeric_limits<double>::infinity(); return true; }
  if (l == "-.inf") { out = -std::numeric_limits<double>::infinity(); return true; }
  if (l == ".nan") { out = std::numeric_limits<double>::quiet_NaN(); return true; }
  if (!std::regex_match(s, number)) return false;
  out = std::strtod(s.c_str(), nullptr);
  return true;
}

[[noreturn]] void fail_at(const std::string& file, const YAML::Mark& mark, const std::string& what) {
  if (mark.is_null()) throw Error(file, what);
  throw Error(file, "line " + std::to_string(mark.line + 1) + ": " + what);
}

json scalar_to_json(const YAML::Node& node, const std::string& file) {
  const std::string& value = node.Scalar();
  const std::string& tag = node.Tag();
  if (tag == "!" ) return value;  // quoted or block scalar: always a string
  if (tag == "tag:yaml.org,2002:str") return value;
  json out;
  bool flag = false;
  if (tag == "?" || tag.empty()) {
    if (is_null_word(value)) return nullptr;
    if (parse_bool_word(value, flag)) return flag;
    if (parse_int_word(value, out)) return out;
    if (parse_float_word(value, out)) return out;
    return value;
  }
  if (tag == "tag:yaml.org,2002:null") return nullptr;
  if (tag == "tag:yaml.org,2002:bool") {
    if (parse_bool_word(value, flag)) return flag;
    fail_at(file, node.Mark(), "'" + value + "' is not a bool");
  }
  if (tag == "tag:yaml.org,2002:int") {
    if (parse_int_word(value, out)) return out;
    fail_at(file, node.Mark(), "'" + value + "' is not an integer");
  }
  if (tag == "tag:yaml.org,2002:float") {
    if (parse_float_word(value, out) || parse_int_word(value, out)) return out.get<double>();
    fail_at(file, node.Mark(), "'" + value + "' is not a number");
  }
  fail_at(file, node.Mark(), "unsupported YAML tag '" + tag + "'");
}

json yaml_to_json(const YAML::Node& node, const std::string& file, int depth) {
  if (depth > kMaxDepth) fail_at(file, node.Mark(), "nesting too deep (a recursive alias?)");
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return nullptr;
    case YAML::NodeType::Scalar:
      return scalar_to_json(node, file);
    case YAML::NodeType::Sequence: {
      json out = json::array();
      for (const YAML::Node& item : node) out.push_back(yaml_to_json(item, file, depth + 1));
      return out;
    }
    case YAML::NodeType::Map: {
      json out = json::object();
      for (const auto& entry : node) {
        const YAML::Node& key = entry.first;
        if (!key.IsScalar()) fail_at(file, key.Mark(), "a key that is not a plain value");
        const std::string& name = key.Scalar();
        if (out.contains(name)) fail_at(file, key.Mark(), "duplicate key '" + name + "'");
        out[name] = yaml_to_json(entry.second, file, depth + 1);
      }
      return out;
    }
  }
  return nullptr;
}

json parse_yaml(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail_at(file, e.mark, e.msg);
  }
  return yaml_to_json(root, file, 0);
}

json parse_json(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // e.byte counts from 1 and points just past the offending character.
    const std::size_t end = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') { ++line; column = 1; } else { ++column; }
    }
    // nlohmann's text repeats the position; keep only its description of the problem.
    std::string what = e.what();
    const std::size_t colon = what.find(": ", what.find("parse error"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw Error(file, "line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + what);
  }
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

bool is_index(const std::string& s) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s) if (c < '0' || c > '9') return false;
  return true;
}

void merge_into(json& base, const json& top) {
  if (!base.is_object() || !top.is_object()) {
    base = top;
    return;
  }
  for (auto it = top.begin(); it != top.end(); ++it) {
    if (base.contains(it.key())) {
      merge_into(base[it.key()], it.value());
    } else {
      base[it.key()] = it.value();
    }
  }
}

}  // namespace

nlohmann::json read_config(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string text = read_file(path);
  std::string ext = lower(path.extension().string());
  // JSON is (nearly) YAML, so anything not named .json goes through the YAML reader.
  json value = ext == ".json" ? parse_json(text, file) : parse_yaml(text, file);
  if (value.is_null()) return json::object();  // an empty (or all-comment) file sets nothing
  if (!value.is_object()) {
    throw Error(file, std::string("top level is ") + (value.is_array() ? "a list" : "a single value") +
                          ", expected a mapping of settings");
  }
  return value;
}

void apply_override(nlohmann::json& config, const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos) {
    throw std::invalid_argument("override '" + assignment + "' is not of the form key.sub=value");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const std::vector<std::string> parts = split_key(key);
  for (const std::string& part : parts) {
    if (part.empty()) throw std::invalid_argument("override '" + assignment + "' has an empty key part");
  }
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;  // not JSON: a plain string such as a path

  if (config.is_null()) config = json::object();
  json* node = &config;
  std::string walked = "(top level)";
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const bool last = i + 1 == parts.size();
    if (node->is_null()) *node = json::object();
    if (node->is_array() && is_index(part)) {
      const std::size_t index = std::stoul(part);
      if (index >= node->size()) {
        throw std::invalid_argument("override '" + assignment + "': index " + part + " is past the end of '" +
                                    walked + "' (" + std::to_string(node->size()) + " items)");
      }
      node = &(*node)[index];
    } else if (node->is_object()) {
      node = &(*node)[part];
    } else {
      throw std::invalid_argument("override '" + assignment + "': '" + walked + "' is a " + node->type_name() +
                                  ", not a mapping");
    }
    walked = i == 0 ? part : walked + "." + part;
    if (last) *node = value;
  }
}

void apply_overrides(nlohmann::json& config, const std::vector<std::string>& assignments) {
  for (const std::string& a : assignments) apply_override(config, a);
}

nlohmann::json resolve_config(const nlohmann::json& defaults, const std::filesystem::path& file,
                              const std::vector<std::string>& overrides) {
  json config = defaults.is_null() ? json::object() : defaults;
  if (!file.empty()) merge_into(config, read_config(file));
  apply_overrides(config, overrides);
  return config;
}

void write_json(const std::filesystem::path& path, const nlohmann::json& value) {
  // Replace rather than throw on invalid UTF-8: a report must still be written.
  std::string text = value.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  text.push_back('\n');
  write_file_atomic(path, text);
}

}  // namespace sh::io
