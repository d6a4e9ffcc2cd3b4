// Job configs: YAML (.yaml, .yml) or JSON (.json) files read into one JSON value, then
// overridden by "--set key.sub=value" flags; the resolved config is written beside outputs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::io {

// Throws sh::Error naming the file and, for syntax errors, the line.
nlohmann::json read_config(const std::filesystem::path& path);
// "a.b.c=value": value is parsed as JSON (numbers, true/false, null, [..], {..}) and falls back to
// a string. Creates missing objects. Throws std::invalid_argument for a malformed override.
void apply_override(nlohmann::json& config, const std::string& assignment);
void apply_overrides(nlohmann::json& config, const std::vector<std::string>& assignments);
// defaults, then the file's values, then overrides (objects merged recursively).
nlohmann::json resolve_config(const nlohmann::json& defaults, const std::filesystem::path& file,
                              const std::vector<std::string>& overrides);
// Atomic, pretty JSON.
void write_json(const std::filesystem::path& path, const nlohmann::json& value);

}  // namespace sh::io
