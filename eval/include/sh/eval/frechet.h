// The Frechet distance between two Gaussians fitted to feature sets: the distance behind FGD
// (and FID). generator-and-benchmark.md 3.1 gives the protocol of the reference code:
//   FD = |mu_a - mu_b|^2 + Tr(S_a + S_b - 2 (S_a S_b)^{1/2}),  S = np.cov (N - 1).
//
// Why not a matrix square root of S_a S_b (scipy.linalg.sqrtm, as the reference code does): the
// product of two covariances is not symmetric, its Schur-based square root picks up imaginary
// parts and loses digits when either matrix is near singular (the 240-d FGD features of a short
// test set give rank-deficient covariances). Only the trace is needed, and
//   Tr (S_a S_b)^{1/2} = Tr (R S_b R)^{1/2} = sum_i sqrt(lambda_i(R S_b R)),  R = S_a^{1/2},
// where R S_b R is symmetric positive semi-definite, so two symmetric eigen-decompositions give it
// exactly (eigenvalues below zero from rounding are clamped to 0). The result is symmetric in a
// and b up to rounding, 0 for identical sets, and never NaN.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::eval {

struct Gaussian {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;  // sample covariance, divided by N - 1 (np.cov)
  int64_t count = 0;    // number of feature vectors it was fitted to
};

// Mean and np.cov of N x D features (rows are samples). Needs N >= 2 and finite values; throws
// std::invalid_argument otherwise.
Gaussian fit_gaussian(const motion::RowMatrixXd& features);

struct FrechetOptions {
  // Added to both covariances' diagonals before the distance. 0 is pytorch-fid / the 2024 BEAT2
  // code (which adds 1e-6 only when sqrtm fails, which the eigen route never does); the 2025
  // emage_evaltools always add 1e-6.
  double diagonal_offset = 0.0;
};

// Throws std::invalid_argument when dimensions differ or values are not finite.
double frechet_distance(const Gaussian& a, const Gaussian& b, const FrechetOptions& options = {});
double frechet_distance(const motion::RowMatrixXd& features_a, const motion::RowMatrixXd& features_b,
                        const FrechetOptions& options = {});

}  // namespace sh::eval
