// Stacking row blocks (per-clip features, per-window rows) into one matrix.
#pragma once

#include <vector>

#include "sh/motion/types.h"

namespace sh::motion {

// The blocks one under the other (np.concatenate(axis=0)); all must have `cols` columns.
inline RowMatrixXd stack_rows(const std::vector<RowMatrixXd>& blocks, Eigen::Index cols) {
  Eigen::Index rows = 0;
  for (const auto& b : blocks) rows += b.rows();
  RowMatrixXd out(rows, cols);
  rows = 0;
  for (const auto& b : blocks) {
    out.middleRows(rows, b.rows()) = b;
    rows += b.rows();
  }
  return out;
}

}  // namespace sh::motion
