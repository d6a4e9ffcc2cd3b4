// Normalisation statistics on disk: an npz with float32 arrays "mean" and "std" of equal length.
#pragma once

#include <filesystem>

#include "sh/motion/normalize.h"

namespace sh::io {

void save_norm_stats(const std::filesystem::path& path, const motion::NormStats& stats);
motion::NormStats load_norm_stats(const std::filesystem::path& path);

}  // namespace sh::io
