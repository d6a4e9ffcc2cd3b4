// A small dense convex QP solver for the task-space inverse-dynamics controller:
//
//     minimise   1/2 x' H x + g' x
//     subject to A x  = b      (me rows, may be 0)
//                C x >= d      (mi rows, may be 0)
//
// with H (n x n) symmetric positive definite. The method is the dual active-set method of
// Goldfarb and Idnani (Math. Programming 27, 1983): start at the unconstrained minimum -H^-1 g
// (dual feasible), add the equality rows (always active, never dropped), then repeatedly add the
// most violated inequality, dropping active inequalities whose multiplier would turn negative.
// Every iterate stays dual feasible, so an early stop still gives a meaningful point, and a
// violated constraint that no dual step can satisfy proves infeasibility.
//
// The steps use H = L L' (Cholesky) and J = L^-T Q with J' N = [R; 0] for the active normals N
// (R upper triangular), kept up to date by Givens rotations when a constraint is added or dropped,
// so nothing is refactorised from scratch. Linearly dependent constraints are detected as a zero
// primal step and handled by a step in the dual space only; dependent, consistent equality rows
// are skipped (their multiplier is reported as 0).
//
// Cost: n^3/3 for the Cholesky plus n^3/3 for L^-T once per solve, then O(n^2 + n (me + mi)) per
// active-set change. Storage is allocated once per solve; the iterations do not allocate.
#pragma once

#include <Eigen/Core>

namespace sh::control {

struct QpProblem {
  Eigen::MatrixXd H;  // n x n, symmetric positive definite (only the lower triangle is read)
  Eigen::VectorXd g;  // n
  Eigen::MatrixXd A;  // me x n
  Eigen::VectorXd b;  // me
  Eigen::MatrixXd C;  // mi x n
  Eigen::VectorXd d;  // mi
};

enum class QpStatus {
  kSolved,         // x optimal within the tolerance
  kInfeasible,     // the constraints have no common point (x: last dual-feasible iterate)
  kMaxIterations,  // stopped early (x: last iterate, dual feasible but not primal feasible)
  kNotConvex,      // the Cholesky factorisation of H failed (not positive definite)
};

const char* qp_status_name(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::kNotConvex;
  Eigen::VectorXd x;
  int iterations = 0;  // active-set changes (equality rows added, inequalities added or dropped)
  int active = 0;      // number of active inequalities at the end
  double objective = 0.0;
  // Multipliers, so callers (and the tests) can check optimality: at a solution
  //   H x + g = A' y + C' lambda,  lambda >= 0,  lambda_i (C x - d)_i = 0.
  Eigen::VectorXd y;       // me (0 for an equality row skipped as redundant)
  Eigen::VectorXd lambda;  // mi (0 for inactive rows)
};

struct QpOptions {
  int max_iterations = 200;  // bound on active-set changes
  double tolerance = 1e-9;   // feasibility: a row counts as violated beyond tolerance * |row|
};

// Throws std::invalid_argument if the dimensions do not agree or g, A, b, C, d are not finite
// (a non-finite or numerically singular H gives kNotConvex).
QpResult solve_qp(const QpProblem& p, const QpOptions& o = {});

}  // namespace sh::control
