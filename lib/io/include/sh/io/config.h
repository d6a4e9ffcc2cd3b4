// Job configs: YAML (.yaml, .yml) or JSON (.json) files read into one JSON value, then
// overridden by "--set key.sub=value" flags; the resolved config is written beside outputs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::io {

// .json files are JSON; anything else is YAML, whose plain scalars are typed by the YAML 1.2
// core schema (true/false, null/~, ints, floats such as 1e-5; "yes" stays a string; quoted
// scalars are strings). The top level must be a mapping; an empty file reads as {}.
// Throws sh::Error naming the file and, for syntax errors and duplicate keys, the line.
nlohmann::json read_config(const std::filesystem::path& path);
// "a.b.c=value": value is parsed as JSON (numbers, true/false, null, [..], {..}) and falls back to
// a string. Creates missing objects; a numeric part indexes an existing list ("steps.1=5").
// Throws std::invalid_argument for a malformed override (the config is left unchanged).
void apply_override(nlohmann::json& config, const std::string& assignment);
void apply_overrides(nlohmann::json& config, const std::vector<std::string>& assignments);
// defaults, then the file's values, then overrides (objects merged recursively, lists and
// scalars replaced). An empty `file` path means no file.
nlohmann::json resolve_config(const nlohmann::json& defaults, const std::filesystem::path& file,
                              const std::vector<std::string>& overrides);
// Atomic, pretty JSON.
void write_json(const std::filesystem::path& path, const nlohmann::json& value);

}  // namespace sh::io
