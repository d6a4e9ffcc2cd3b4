// Normalisation statistics as an npz of float32 "mean" and "std" (what the Python side of the
// peers saves with np.savez), checked on the way in and out: a zero or negative std would turn
// every normalised frame into inf or NaN far from where the file was read.
#include "sh/io/norm_stats.h"

#include <cmath>

#include "sh/core/error.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

void validate(const Eigen::VectorXd& mean, const Eigen::VectorXd& std, const std::string& where) {
  if (mean.size() != std.size()) {
    throw Error(where, "'mean' has " + std::to_string(mean.size()) + " values but 'std' has " +
                           std::to_string(std.size()));
  }
  if (mean.size() == 0) throw Error(where, "'mean' and 'std' are empty");
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    if (!std::isfinite(mean[i])) throw Error(where, "'mean' is not finite at index " + std::to_string(i));
    if (!std::isfinite(std[i]) || !(std[i] > 0.0)) {
      throw Error(where, "'std' must be positive and finite, but std[" + std::to_string(i) +
                             "] = " + std::to_string(std[i]));
    }
  }
}

// Accepts (D,) and numpy keepdims shapes such as (1, D).
Eigen::VectorXd read_vector(const NpzFile& npz, const std::string& key) {
  const NpyArray& a = npz.at(key);
  const std::string where = npz.path + "[" + key + "]";
  if (a.dtype != DType::kF4 && a.dtype != DType::kF8) {
    throw Error(where, std::string("has dtype ") + dtype_descr(a.dtype) + ", expected float32 (<f4)");
  }
  if (a.ndim() < 1) throw Error(where, "is a scalar, expected a vector");
  for (int k = 0; k + 1 < a.ndim(); ++k) {
    if (a.shape[k] != 1) throw Error(where, "is not a vector (shape has more than one non-unit extent)");
  }
  const std::vector<double> values = a.to_doubles();
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace

void save_norm_stats(const std::filesystem::path& path, const motion::NormStats& stats) {
  validate(stats.mean, stats.std, path.string());
  for (Eigen::Index i = 0; i < stats.std.size(); ++i) {
    if (!(static_cast<float>(stats.std[i]) > 0.0f) || !std::isfinite(static_cast<float>(stats.std[i])) ||
        !std::isfinite(static_cast<float>(stats.mean[i]))) {
      throw Error(path.string(), "statistics at index " + std::to_string(i) + " do not fit float32");
    }
  }
  const std::vector<double> mean(stats.mean.data(), stats.mean.data() + stats.mean.size());
  const std::vector<double> std(stats.std.data(), stats.std.data() + stats.std.size());
  NpzMembers members;
  members["mean"] = make_vector(mean, DType::kF4);
  members["std"] = make_vector(std, DType::kF4);
  write_npz(path, members, /*compressed=*/false);
}

motion::NormStats load_norm_stats(const std::filesystem::path& path) {
  const NpzFile npz = read_npz(path);
  motion::NormStats stats;
  stats.mean = read_vector(npz, "mean");
  stats.std = read_vector(npz, "std");
  validate(stats.mean, stats.std, path.string());
  return stats;
}

}  // namespace sh::io
