// The dense Goldfarb-Idnani QP solver: closed forms, brute-force active-set enumeration on small
// problems, the KKT conditions on whole-body-controller-sized problems, and the failure modes.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "sh/control/qp.h"

namespace sh::control {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd randn(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = N(rng);
  return M;
}

VectorXd uniform(int n, double lo, double hi, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(lo, hi);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = U(rng);
  return v;
}

// Well-conditioned SPD plus an optional diagonal scaling (a spread of task weights).
MatrixXd random_spd(int n, std::mt19937& rng, double scale_decades = 0.0) {
  const MatrixXd M = randn(n, n, rng);
  MatrixXd H = M * M.transpose() / n + 0.1 * MatrixXd::Identity(n, n);
  if (scale_decades > 0) {
    const VectorXd e = uniform(n, -scale_decades / 2, scale_decades / 2, rng);
    const VectorXd D = e.unaryExpr([](double v) { return std::pow(10.0, v); });
    H = D.asDiagonal() * H * D.asDiagonal();
  }
  return 0.5 * (H + H.transpose());
}

double objective(const QpProblem& p, const VectorXd& x) { return 0.5 * x.dot(p.H * x) + p.g.dot(x); }

// Feasible by construction: b = A x0, d = C x0 - slack, slack in [0, 1).
QpProblem random_problem(int n, int me, int mi, std::mt19937& rng, double g_scale = 10.0,
                         double scale_decades = 0.0) {
  QpProblem p;
  p.H = random_spd(n, rng, scale_decades);
  p.g = g_scale * randn(n, 1, rng);
  p.A = randn(me, n, rng);
  p.C = randn(mi, n, rng);
  const VectorXd x0 = randn(n, 1, rng);
  p.b = p.A * x0;
  p.d = p.C * x0 - uniform(mi, 0.0, 1.0, rng);
  return p;
}

// The equality-constrained minimiser over the rows E (H x + g = E' y, E x = e), if E has full rank.
bool solve_equality_qp(const MatrixXd& H, const VectorXd& g, const MatrixXd& E, const VectorXd& e,
                       VectorXd* x) {
  const int n = int(H.rows()), m = int(E.rows());
  MatrixXd K = MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = H;
  K.topRightCorner(n, m) = -E.transpose();
  K.bottomLeftCorner(m, n) = E;
  VectorXd rhs(n + m);
  rhs << -g, e;
  const Eigen::FullPivLU<MatrixXd> lu(K);
  if (!lu.isInvertible()) return false;
  *x = lu.solve(rhs).head(n);
  return true;
}

void expect_kkt(const QpProblem& p, const QpResult& r, double tol = 1e-7) {
  ASSERT_EQ(r.status, QpStatus::kSolved) << qp_status_name(r.status);
  ASSERT_EQ(r.y.size(), p.A.rows());
  ASSERT_EQ(r.lambda.size(), p.C.rows());
  const VectorXd& x = r.x;
  if (p.A.rows() > 0) {
    EXPECT_LE((p.A * x - p.b).lpNorm<Eigen::Infinity>(), tol) << "equalities";
  }
  if (p.C.rows() > 0) {
    const VectorXd s = p.C * x - p.d;
    EXPECT_GE(s.minCoeff(), -tol) << "inequalities";
    EXPECT_GE(r.lambda.minCoeff(), 0.0) << "dual feasibility";
    const double lscale = 1.0 + r.lambda.lpNorm<Eigen::Infinity>();
    EXPECT_LE((r.lambda.array() * s.array()).abs().maxCoeff(), tol * lscale) << "complementarity";
    int positive = 0;
    for (int i = 0; i < r.lambda.size(); ++i) positive += r.lambda[i] > 0;
    EXPECT_LE(positive, r.active);
  }
  VectorXd grad = p.H * x + p.g;
  if (p.A.rows() > 0) grad -= p.A.transpose() * r.y;
  if (p.C.rows() > 0) grad -= p.C.transpose() * r.lambda;
  EXPECT_LE(grad.lpNorm<Eigen::Infinity>(), tol * (1.0 + p.g.lpNorm<Eigen::Infinity>())) << "stationarity";
  EXPECT_NEAR(r.objective, objective(p, x), 1e-9 * (1.0 + std::abs(r.objective)));
}

TEST(Qp, StatusNames) {
  EXPECT_STREQ(qp_status_name(QpStatus::kSolved), "solved");
  EXPECT_STREQ(qp_status_name(QpStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(qp_status_name(QpStatus::kMaxIterations), "max_iterations");
  EXPECT_STREQ(qp_status_name(QpStatus::kNotConvex), "not_convex");
}

TEST(Qp, SolvesUnconstrained) {
  std::mt19937 rng(7);
  QpProblem p;  // A, b, C, d left default-constructed (0 x 0)
  p.H = random_spd(8, rng);
  p.g = randn(8, 1, rng);
  const QpResult r = solve_qp(p);
  ASSERT_EQ(r.status, QpStatus::kSolved);
  const VectorXd expected = -p.H.fullPivLu().solve(p.g);
  EXPECT_LE((r.x - expected).norm(), 1e-12 * (1 + expected.norm()));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.active, 0);
  EXPECT_NEAR(r.objective, -0.5 * p.g.dot(p.H.fullPivLu().solve(p.g)), 1e-12);
}

TEST(Qp, SolvesEqualityOnly) {
  std::mt19937 rng(11);
  QpProblem p = random_problem(10, 4, 0, rng);
  VectorXd expected;
  ASSERT_TRUE(solve_equality_qp(p.H, p.g, p.A, p.b, &expected));
  const QpResult r = solve_qp(p);
  ASSERT_EQ(r.status, QpStatus::kSolved);
  EXPECT_LE((r.x - expected).norm(), 1e-10 * (1 + expected.norm()));
  EXPECT_EQ(r.iterations, 4);
  EXPECT_EQ(r.active, 0);
  expect_kkt(p, r, 1e-10);
}

// 3^n enumeration: every variable free, at its lower or at its upper bound.
VectorXd brute_force_box(const QpProblem& p, const VectorXd& lo, const VectorXd& hi) {
  const int n = int(p.H.rows());
  int combos = 1;
  for (int i = 0; i < n; ++i) combos *= 3;
  double best = std::numeric_limits<double>::infinity();
  VectorXd best_x;
  for (int c = 0; c < combos; ++c) {
    std::vector<int> state(n), free_idx;
    VectorXd x = VectorXd::Zero(n);
    for (int i = 0, k = c; i < n; ++i, k /= 3) {
      state[i] = k % 3;
      if (state[i] == 0) free_idx.push_back(i);
      if (state[i] == 1) x[i] = lo[i];
      if (state[i] == 2) x[i] = hi[i];
    }
    const int nf = int(free_idx.size());
    if (nf > 0) {
      MatrixXd Hff(nf, nf);
      VectorXd rhs(nf);
      for (int a = 0; a < nf; ++a) {
        rhs[a] = -p.g[free_idx[a]];
        for (int i = 0; i < n; ++i)
          if (state[i] != 0) rhs[a] -= p.H(free_idx[a], i) * x[i];
        for (int b = 0; b < nf; ++b) Hff(a, b) = p.H(free_idx[a], free_idx[b]);
      }
      const VectorXd xf = Hff.llt().solve(rhs);
      for (int a = 0; a < nf; ++a) x[free_idx[a]] = xf[a];
    }
    if (((x - lo).array() < -1e-12).any() || ((hi - x).array() < -1e-12).any()) continue;
    const double f = objective(p, x);
    if (f < best) {
      best = f;
      best_x = x;
    }
  }
  return best_x;
}

TEST(Qp, MatchesBruteForceOnBoxes) {
  const int n = 6;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    QpProblem p;
    p.H = random_spd(n, rng);
    p.g = 3.0 * randn(n, 1, rng);
    const VectorXd lo = uniform(n, -1.0, -0.1, rng), hi = uniform(n, 0.1, 1.0, rng);
    p.C.resize(2 * n, n);
    p.C << MatrixXd::Identity(n, n), -MatrixXd::Identity(n, n);
    p.d.resize(2 * n);
    p.d << lo, -hi;
    const VectorXd expected = brute_force_box(p, lo, hi);
    const QpResult r = solve_qp(p);
    ASSERT_EQ(r.status, QpStatus::kSolved);
    EXPECT_LE((r.x - expected).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_NEAR(r.objective, objective(p, expected), 1e-9);
    EXPECT_GT(r.active, 0);
    expect_kkt(p, r, 1e-9);
  }
}

// General inequalities: the optimum is the equality-constrained minimiser of some independent
// subset of the rows, so the best feasible such minimiser over all subsets is the optimum.
TEST(Qp, MatchesBruteForceOnRandomInequalities) {
  const int n = 6, me = 1, mi = 10;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(100 + seed);
    const QpProblem p = random_problem(n, me, mi, rng, 5.0);
    double best = std::numeric_limits<double>::infinity();
    VectorXd best_x;
    for (int mask = 0; mask < (1 << mi); ++mask) {
      std::vector<int> rows;
      for (int i = 0; i < mi; ++i)
        if (mask & (1 << i)) rows.push_back(i);
      if (int(rows.size()) + me > n) continue;
      MatrixXd E(me + rows.size(), n);
      VectorXd e(me + rows.size());
      E.topRows(me) = p.A;
      e.head(me) = p.b;
      for (size_t k = 0; k < rows.size(); ++k) {
        E.row(me + k) = p.C.row(rows[k]);
        e[me + k] = p.d[rows[k]];
      }
      VectorXd x;
      if (!solve_equality_qp(p.H, p.g, E, e, &x)) continue;
      if ((p.C * x - p.d).minCoeff() < -1e-10) continue;
      const double f = objective(p, x);
      if (f < best) {
        best = f;
        best_x = x;
      }
    }
    ASSERT_GT(best_x.size(), 0);
    const QpResult r = solve_qp(p);
    ASSERT_EQ(r.status, QpStatus::kSolved);
    EXPECT_LE((r.x - best_x).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_NEAR(r.objective, best, 1e-8 * (1 + std::abs(best)));
    expect_kkt(p, r, 1e-9);
  }
}

// The size of the whole-body controller's QP: 60 variables, 18 equalities, 100 inequalities.
TEST(Qp, SatisfiesKktOnWholeBodySizedProblems) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(1000 + seed);
    // Every other seed spreads the Hessian's diagonal over two decades, like mixed task weights.
    const QpProblem p = random_problem(60, 18, 100, rng, 10.0, seed % 2 ? 0.0 : 2.0);
    const QpResult r = solve_qp(p);
    expect_kkt(p, r);
    EXPECT_GT(r.active, 0);
    EXPECT_LE(r.active, 60 - 18);
  }
}

// Two corner constraints are active at (0, -1) when x2 >= 0 becomes violated; its normal depends
// on them, so the solver must step in the dual space only, drop x1 + x2 >= -1, then add x2 >= 0.
TEST(Qp, StepsInDualSpaceForDependentConstraint) {
  QpProblem p;
  p.H = MatrixXd::Identity(2, 2);
  p.g = VectorXd::Constant(2, 10.0);
  p.C.resize(3, 2);
  p.C << 1, 0, 0, 1, 1, 1;
  p.d = VectorXd(3);
  p.d << 0, 0, -1;
  const QpResult r = solve_qp(p);
  expect_kkt(p, r, 1e-12);
  EXPECT_LE(r.x.norm(), 1e-12);
  EXPECT_NEAR(r.lambda[0], 10.0, 1e-12);
  EXPECT_NEAR(r.lambda[1], 10.0, 1e-12);
  EXPECT_EQ(r.lambda[2], 0.0);
  EXPECT_EQ(r.active, 2);
  EXPECT_EQ(r.iterations, 4);  // add c3, add c1 (or c2), dual step + drop c3, add the other
}

TEST(Qp, ReportsInfeasibleInequalities) {
  QpProblem p;
  p.H = MatrixXd::Identity(3, 3);
  p.g = VectorXd::Zero(3);
  p.C = MatrixXd::Zero(2, 3);
  p.C(0, 0) = 1;   //  x0 >= 1
  p.C(1, 0) = -1;  // -x0 >= 0
  p.d = VectorXd(2);
  p.d << 1, 0;
  EXPECT_EQ(solve_qp(p).status, QpStatus::kInfeasible);
}

TEST(Qp, ReportsInfeasibleOnLargeProblem) {
  std::mt19937 rng(5);
  QpProblem p = random_problem(60, 18, 100, rng);
  // Append a row and its negation with a gap: c'x >= 1 and c'x <= 0.
  const VectorXd c = randn(60, 1, rng);
  p.C.conservativeResize(102, 60);
  p.C.row(100) = c.transpose();
  p.C.row(101) = -c.transpose();
  p.d.conservativeResize(102);
  p.d[100] = 1.0;
  p.d[101] = 0.0;
  EXPECT_EQ(solve_qp(p).status, QpStatus::kInfeasible);
}

TEST(Qp, ReportsInconsistentEqualities) {
  QpProblem p;
  p.H = MatrixXd::Identity(2, 2);
  p.g = VectorXd::Zero(2);
  p.A.resize(2, 2);
  p.A << 1, 1, 2, 2;  // x0 + x1 = 1 and x0 + x1 = 2
  p.b = VectorXd(2);
  p.b << 1, 4;
  EXPECT_EQ(solve_qp(p).status, QpStatus::kInfeasible);
}

TEST(Qp, ReportsEqualityAgainstInequality) {
  QpProblem p;
  p.H = MatrixXd::Identity(2, 2);
  p.g = VectorXd::Zero(2);
  p.A = (MatrixXd(1, 2) << 1, 0).finished();  // x0 = 2
  p.b = VectorXd::Constant(1, 2.0);
  p.C = (MatrixXd(1, 2) << -1, 0).finished();  // x0 <= 1
  p.d = VectorXd::Constant(1, -1.0);
  EXPECT_EQ(solve_qp(p).status, QpStatus::kInfeasible);
}

TEST(Qp, ReportsNotConvex) {
  QpProblem p;
  p.g = VectorXd::Ones(2);
  p.H = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();  // indefinite
  EXPECT_EQ(solve_qp(p).status, QpStatus::kNotConvex);
  p.H = (MatrixXd(2, 2) << 1, 1, 1, 1).finished();  // semidefinite, singular
  EXPECT_EQ(solve_qp(p).status, QpStatus::kNotConvex);
  p.H = MatrixXd::Zero(2, 2);
  EXPECT_EQ(solve_qp(p).status, QpStatus::kNotConvex);
  p.H = MatrixXd::Identity(2, 2);
  p.H(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_qp(p).status, QpStatus::kNotConvex);
}

TEST(Qp, ToleratesRedundantEqualities) {
  std::mt19937 rng(23);
  const QpProblem base = random_problem(20, 5, 30, rng);
  QpProblem p = base;
  // Duplicate two rows (one scaled and negated) and add a combination of two others.
  p.A.resize(8, 20);
  p.A << base.A, base.A.row(1), -3.0 * base.A.row(3), base.A.row(0) + 2.0 * base.A.row(4);
  p.b.resize(8);
  p.b << base.b, base.b[1], -3.0 * base.b[3], base.b[0] + 2.0 * base.b[4];
  const QpResult expected = solve_qp(base);
  const QpResult r = solve_qp(p);
  ASSERT_EQ(expected.status, QpStatus::kSolved);
  expect_kkt(p, r);
  EXPECT_LE((r.x - expected.x).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_EQ(r.active, expected.active);
}

TEST(Qp, ToleratesDuplicatedInequalities) {
  std::mt19937 rng(29);
  const QpProblem base = random_problem(20, 5, 30, rng);
  QpProblem p = base;
  p.C.resize(60, 20);
  p.C << base.C, 2.0 * base.C;
  p.d.resize(60);
  p.d << base.d, 2.0 * base.d;
  const QpResult expected = solve_qp(base);
  const QpResult r = solve_qp(p);
  ASSERT_EQ(expected.status, QpStatus::kSolved);
  expect_kkt(p, r);
  EXPECT_LE((r.x - expected.x).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(Qp, StopsAtIterationLimit) {
  std::mt19937 rng(31);
  const QpProblem p = random_problem(60, 18, 100, rng);
  QpOptions o;
  o.max_iterations = 20;  // fewer than the 18 equalities plus the inequalities needed
  const QpResult r = solve_qp(p, o);
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 20);
  EXPECT_EQ(r.x.size(), 60);
}

TEST(Qp, RejectsMismatchedDimensions) {
  QpProblem p;
  p.H = MatrixXd::Identity(3, 3);
  p.g = VectorXd::Zero(2);
  EXPECT_THROW(solve_qp(p), std::invalid_argument);
  p.g = VectorXd::Zero(3);
  p.C = MatrixXd::Identity(2, 3);
  p.d = VectorXd::Zero(1);
  EXPECT_THROW(solve_qp(p), std::invalid_argument);
}

}  // namespace
}  // namespace sh::control
