#include "sh/eval/frechet.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

namespace sh::eval {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("frechet_distance: " + what);
}

// R = S^{1/2} of a symmetric positive semi-definite matrix (negative rounding clamped).
Eigen::MatrixXd psd_sqrt(const Eigen::MatrixXd& s) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s);
  require(eig.info() == Eigen::Success, "eigen-decomposition failed");
  const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

Gaussian fit_gaussian(const motion::RowMatrixXd& features) {
  if (features.rows() < 2) {
    throw std::invalid_argument("fit_gaussian: needs at least 2 feature vectors, got " +
                                std::to_string(features.rows()));
  }
  if (!features.allFinite()) throw std::invalid_argument("fit_gaussian: features hold NaN or inf");
  Gaussian g;
  g.count = features.rows();
  g.mean = features.colwise().mean().transpose();
  const Eigen::MatrixXd centred = features.rowwise() - g.mean.transpose();
  g.cov = centred.transpose() * centred / static_cast<double>(features.rows() - 1);
  return g;
}

double frechet_distance(const Gaussian& a, const Gaussian& b, const FrechetOptions& options) {
  const Eigen::Index d = a.mean.size();
  require(d > 0, "empty Gaussian");
  require(b.mean.size() == d && a.cov.rows() == d && a.cov.cols() == d && b.cov.rows() == d && b.cov.cols() == d,
          "dimensions differ (" + std::to_string(a.mean.size()) + " and " + std::to_string(b.mean.size()) + ")");
  require(a.mean.allFinite() && b.mean.allFinite() && a.cov.allFinite() && b.cov.allFinite(),
          "NaN or inf in a mean or covariance");
  require(options.diagonal_offset >= 0.0 && std::isfinite(options.diagonal_offset), "diagonal_offset must be >= 0");
  // Symmetrise: covariances built in floating point (or read from files) are symmetric only to
  // rounding, and the self-adjoint solver reads one triangle.
  Eigen::MatrixXd sa = 0.5 * (a.cov + a.cov.transpose()), sb = 0.5 * (b.cov + b.cov.transpose());
  sa.diagonal().array() += options.diagonal_offset;
  sb.diagonal().array() += options.diagonal_offset;
  const Eigen::MatrixXd r = psd_sqrt(sa);
  Eigen::MatrixXd m = r * sb * r;
  m = 0.5 * (m + m.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m, Eigen::EigenvaluesOnly);
  require(eig.info() == Eigen::Success, "eigen-decomposition failed");
  const double tr_sqrt = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  const double fd = (a.mean - b.mean).squaredNorm() + sa.trace() + sb.trace() - 2.0 * tr_sqrt;
  // Identical inputs give rounding-level negatives; a distance is never below 0.
  return fd > 0.0 ? fd : 0.0;
}

double frechet_distance(const motion::RowMatrixXd& features_a, const motion::RowMatrixXd& features_b,
                        const FrechetOptions& options) {
  require(features_a.cols() == features_b.cols(), "feature sizes differ (" + std::to_string(features_a.cols()) +
                                                      " and " + std::to_string(features_b.cols()) + ")");
  return frechet_distance(fit_gaussian(features_a), fit_gaussian(features_b), options);
}

}  // namespace sh::eval
