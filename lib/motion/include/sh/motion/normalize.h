// Per-dimension z-score normalisation statistics: x' = (x - mean) / std.
// Population std over all frames, floored at `min_std` so constant channels stay finite
// (the BEAT2 jaw channel has std ~1e-5). Saving and loading live in sh::io (norm_stats.h).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::motion {

struct NormStats {
  Eigen::VectorXd mean;
  Eigen::VectorXd std;
  int dims() const { return static_cast<int>(mean.size()); }
};

// Over the rows of every matrix (all must have the same number of columns).
NormStats compute_norm_stats(const std::vector<const RowMatrixXd*>& clips, double min_std = 1e-8);
NormStats compute_norm_stats(const RowMatrixXd& frames, double min_std = 1e-8);
// The statistics of a column subset (e.g. one part of the 333-d frame).
NormStats select_columns(const NormStats& stats, const std::vector<int>& columns);

RowMatrixXd normalize(const RowMatrixXd& x, const NormStats& stats);
RowMatrixXd denormalize(const RowMatrixXd& x, const NormStats& stats);

}  // namespace sh::motion
