// L1 diversity (L1div) as the BEAT2 evaluation computes it (generator-and-benchmark.md 3.3): on
// FK joint positions (55 joints x xyz, global orientation applied, no translation, metres), per
// clip the sum over frames and all 165 coordinates of |p - mean over frames of p|; over a dataset
// the sum of those sums divided by the total frame count.
#pragma once

#include <cstdint>
#include <vector>

#include "sh/motion/types.h"

namespace sh::eval {

struct L1DiversitySum {
  double sum = 0.0;    // summed absolute deviation from the clip's mean pose
  int64_t frames = 0;
};

L1DiversitySum l1_diversity_clip(const motion::RowMatrixXd& joints);
double l1_diversity(const std::vector<L1DiversitySum>& clips);  // 0 when there are no frames

// The folded coordinates |p - mean p| the reference leaves in place (BeatOptions'
// reference_l1div_fold); T x D in, T x D out.
motion::RowMatrixXd l1_fold(const motion::RowMatrixXd& joints);

}  // namespace sh::eval
