// Reading the fields of the JSON configs (rvq_config, denoiser_config, gen_config) the same way:
// a key's value if present, unknown keys refused, and the profile's defaults merged under the
// file and the overrides. Internal to lib/nn; torch-free.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/core/error.h"

namespace sh::nn::config {

// *value = section[key] when the key is there; sh::Error("'<prefix><key>' has the wrong type").
template <typename T>
void take(const nlohmann::json& section, const char* key, T* value, const std::string& where,
          const std::string& prefix = "") {
  if (!section.contains(key)) return;
  try {
    *value = section.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(where, "'" + prefix + key + "' has the wrong type: " + section.at(key).dump());
  }
}

// sh::Error("unknown key '<prefix><key>'") for a key of `section` that `known` lacks, and
// "'<section>' must be a mapping" when it is not an object.
void reject_unknown(const nlohmann::json& section, const nlohmann::json& known, const std::string& where,
                    const std::string& prefix);

inline void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw Error(where, what);
}

// The defaults of the profile the file names (or the override "profile=..." or `profile`),
// then the file, then the overrides. defaults_of throws std::invalid_argument for an unknown
// profile; that becomes sh::Error naming the file (or "profile").
nlohmann::json resolve_with_profile(const std::string& file, const std::vector<std::string>& overrides,
                                    const std::string& profile,
                                    const std::function<nlohmann::json(const std::string&)>& defaults_of);

}  // namespace sh::nn::config
