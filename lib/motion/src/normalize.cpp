// Z-score statistics (generator-and-benchmark.md 1.4): per-dimension mean and population
// std over every frame of every clip, std floored so constant channels stay finite.
#include "sh/motion/normalize.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sh::motion {
namespace {

void require_dims(const RowMatrixXd& x, const NormStats& stats, const char* fn) {
  if (stats.std.size() != stats.mean.size()) {
    throw std::invalid_argument(std::string(fn) + ": statistics have " +
                                std::to_string(stats.mean.size()) + " means but " +
                                std::to_string(stats.std.size()) + " stds");
  }
  if (x.cols() != stats.dims()) {
    throw std::invalid_argument(std::string(fn) + ": data has " + std::to_string(x.cols()) +
                                " columns, statistics have " + std::to_string(stats.dims()));
  }
}

}  // namespace

NormStats compute_norm_stats(const std::vector<const RowMatrixXd*>& clips, double min_std) {
  if (clips.empty()) throw std::invalid_argument("compute_norm_stats: no clips");
  Eigen::Index D = -1, N = 0;
  for (const RowMatrixXd* c : clips) {
    if (!c) throw std::invalid_argument("compute_norm_stats: null clip");
    if (D >= 0 && c->cols() != D) {
      throw std::invalid_argument("compute_norm_stats: clips have " + std::to_string(D) +
                                  " and " + std::to_string(c->cols()) + " columns");
    }
    D = c->cols();
    N += c->rows();
  }
  if (N == 0) throw std::invalid_argument("compute_norm_stats: no frames");
  // Two passes (mean, then squared deviations): one-pass sums lose the small variances of
  // channels like the jaw, whose std (~1e-5) is far below their mean.
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(D);
  for (const RowMatrixXd* c : clips) sum += c->colwise().sum().transpose();
  NormStats s;
  s.mean = sum / static_cast<double>(N);
  Eigen::VectorXd sq = Eigen::VectorXd::Zero(D);
  for (const RowMatrixXd* c : clips) {
    sq += (c->rowwise() - s.mean.transpose()).array().square().colwise().sum().matrix().transpose();
  }
  s.std.resize(D);
  for (Eigen::Index d = 0; d < D; ++d) {
    s.std(d) = std::max(std::sqrt(sq(d) / static_cast<double>(N)), min_std);
  }
  return s;
}

NormStats compute_norm_stats(const RowMatrixXd& frames, double min_std) {
  return compute_norm_stats(std::vector<const RowMatrixXd*>{&frames}, min_std);
}

NormStats select_columns(const NormStats& stats, const std::vector<int>& columns) {
  NormStats s;
  s.mean.resize(static_cast<Eigen::Index>(columns.size()));
  s.std.resize(static_cast<Eigen::Index>(columns.size()));
  for (size_t i = 0; i < columns.size(); ++i) {
    const int c = columns[i];
    if (c < 0 || c >= stats.dims() || c >= stats.std.size()) {
      throw std::invalid_argument("select_columns: column " + std::to_string(c) +
                                  " outside statistics of " + std::to_string(stats.dims()) +
                                  " dims");
    }
    s.mean(i) = stats.mean(c);
    s.std(i) = stats.std(c);
  }
  return s;
}

RowMatrixXd normalize(const RowMatrixXd& x, const NormStats& stats) {
  require_dims(x, stats, "normalize");
  for (Eigen::Index i = 0; i < stats.std.size(); ++i) {
    if (!(stats.std(i) > 0.0) || !std::isfinite(stats.std(i))) {
      throw std::invalid_argument("normalize: std of dimension " + std::to_string(i) +
                                  " is " + std::to_string(stats.std(i)) +
                                  " (must be positive and finite)");
    }
  }
  return ((x.rowwise() - stats.mean.transpose()).array().rowwise() /
          stats.std.transpose().array())
      .matrix();
}

RowMatrixXd denormalize(const RowMatrixXd& x, const NormStats& stats) {
  require_dims(x, stats, "denormalize");
  return ((x.array().rowwise() * stats.std.transpose().array()).matrix().rowwise() +
          stats.mean.transpose());
}

}  // namespace sh::motion
