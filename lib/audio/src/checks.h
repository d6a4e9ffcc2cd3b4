// Argument checks shared by lib/audio's functions (private). Bad arguments are programming
// errors of the caller, reported as std::invalid_argument("<function>: <problem>").
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace sh::audio::detail {

inline void require(bool ok, const char* fn, const std::string& problem) {
  if (!ok) throw std::invalid_argument(std::string(fn) + ": " + problem);
}

inline void require_positive(int value, const char* fn, const char* name) {
  require(value > 0, fn, std::string(name) + " must be positive, got " + std::to_string(value));
}

// NaN or infinity would silently poison every later frame (log10, max), as librosa also refuses.
inline void require_finite(const std::vector<float>& samples, const char* fn) {
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(samples[i])) {
      require(false, fn, "sample " + std::to_string(i) + " is not finite (" + std::to_string(samples[i]) + ")");
    }
  }
}

}  // namespace sh::audio::detail
