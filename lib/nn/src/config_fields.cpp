#include "config_fields.h"

#include <stdexcept>

#include "sh/io/config.h"

namespace sh::nn::config {
using nlohmann::json;

void reject_unknown(const json& section, const json& known, const std::string& where, const std::string& prefix) {
  if (!section.is_object()) throw Error(where, "'" + prefix.substr(0, prefix.size() - 1) + "' must be a mapping");
  for (auto it = section.begin(); it != section.end(); ++it) {
    if (!known.contains(it.key())) throw Error(where, "unknown key '" + prefix + it.key() + "'");
  }
}

json resolve_with_profile(const std::string& file, const std::vector<std::string>& overrides,
                          const std::string& profile, const std::function<json(const std::string&)>& defaults_of) {
  std::string name = profile;
  if (!file.empty()) {
    const json from_file = io::read_config(file);
    if (from_file.contains("profile")) {
      if (!from_file["profile"].is_string()) throw Error(file, "'profile' must be a string");
      name = from_file["profile"].get<std::string>();
    }
  }
  // An override of the profile itself changes the defaults too.
  for (const auto& o : overrides) {
    if (o.rfind("profile=", 0) == 0) name = o.substr(8);
  }
  json defaults;
  try {
    defaults = defaults_of(name);
  } catch (const std::invalid_argument& e) {
    throw Error(file.empty() ? "profile" : file, e.what());
  }
  return io::resolve_config(defaults, file, overrides);
}

}  // namespace sh::nn::config
