#include "sh/eval/diversity.h"

namespace sh::eval {

motion::RowMatrixXd l1_fold(const motion::RowMatrixXd& joints) {
  if (joints.rows() == 0) return joints;
  const Eigen::RowVectorXd mean = joints.colwise().mean();
  return (joints.rowwise() - mean).cwiseAbs();
}

L1DiversitySum l1_diversity_clip(const motion::RowMatrixXd& joints) {
  L1DiversitySum out;
  out.frames = joints.rows();
  if (joints.rows() > 0) out.sum = l1_fold(joints).sum();
  return out;
}

double l1_diversity(const std::vector<L1DiversitySum>& clips) {
  double sum = 0.0;
  int64_t frames = 0;
  for (const L1DiversitySum& c : clips) {
    sum += c.sum;
    frames += c.frames;
  }
  return frames > 0 ? sum / static_cast<double>(frames) : 0.0;
}

}  // namespace sh::eval
