// Goldfarb-Idnani dual active-set QP solver (see qp.h for the problem form and the method).
//
// Notation, as in the paper: N holds the normals of the q active constraints as columns, in the
// order they were added (equalities first). J = L^-T Q is n x n with J' N = [R; 0], R upper
// triangular q x q. For a constraint normal n+, with d = J' n+ = [d1; d2] (d1 the first q rows):
//   primal step direction  z = J2 d2        (J2: the last n - q columns of J)
//   dual step direction    r = R^-1 d1      (how the active multipliers change per unit step)
// and z' n+ = |d2|^2, which is zero exactly when n+ depends on the active normals.
#include "sh/control/qp.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace sh::control {

const char* qp_status_name(QpStatus s) {
  switch (s) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kMaxIterations: return "max_iterations";
    case QpStatus::kNotConvex: return "not_convex";
  }
  return "?";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// n+ counts as linearly dependent on the active normals when |d2| <= kDependent * |d|: d is n+
// in the H^-1 metric, so this is the sine of its angle to the active span, independent of the
// scaling of the row and of H.
constexpr double kDependent = 1e-10;
// H counts as numerically singular (not convex) when its smallest Cholesky pivot squared is below
// this times n times the largest: J = L^-T would then be dominated by rounding noise.
constexpr double kSingularPivot = std::numeric_limits<double>::epsilon();

// The Givens rotation (c, s) that maps (a, b) to (hypot(a, b), 0). Plain sqrt rather than
// std::hypot, whose over/underflow guard cost 10% of a solve: the entries here are nowhere near
// 1e150 or 1e-150 for any problem the controller can pose.
struct Givens {
  double c = 1.0, s = 0.0, h = 0.0;
  Givens(double a, double b) : h(std::sqrt(a * a + b * b)) {
    if (h > 0) {
      c = a / h;
      s = b / h;
    }
  }
};

// Columns (j0, j1) of M <- (c m0 + s m1, c m1 - s m0): J G, which keeps J' N = G' [R; 0] true when
// the same rotation is applied to the rows of d or R.
void rotate_columns(Eigen::MatrixXd& M, int j0, int j1, const Givens& G) {
  double* p0 = M.col(j0).data();
  double* p1 = M.col(j1).data();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    const double a = p0[i], b = p1[i];
    p0[i] = G.c * a + G.s * b;
    p1[i] = G.c * b - G.s * a;
  }
}

class GoldfarbIdnani {
 public:
  GoldfarbIdnani(const QpProblem& p, const QpOptions& o)
      : p_(p), o_(o), n_(int(p.H.rows())), me_(int(p.A.rows())), mi_(int(p.C.rows())) {}

  QpResult solve();

 private:
  // d = J' n+, then z and r; returns true when n+ depends on the active normals (z = 0).
  bool compute_step(int k);
  // Rotates d (and J) so that d2 becomes (|d2|, 0, ..., 0), then appends d1 and |d2| to R.
  void add_constraint(int k);
  // Removes the active constraint at position l and restores R to triangular form.
  void drop_constraint(int l);
  QpResult finish(QpStatus status);

  const QpProblem& p_;
  const QpOptions& o_;
  const int n_, me_, mi_;

  Eigen::MatrixXd N_;       // n x (me + mi): all normals as columns (equalities sign-adjusted)
  Eigen::VectorXd rhs_;     // me + mi: b (sign-adjusted) then d
  Eigen::VectorXd norm_;    // |row| of every constraint, to make violations scale-invariant
  std::vector<double> eq_sign_;  // +-1: equality rows are flipped so that they start violated below
  Eigen::MatrixXd J_, R_;
  Eigen::VectorXd x_, d_, z_, r_, u_, slack_;
  std::vector<int> active_;      // constraint index (into N_) at each active position
  std::vector<char> is_active_;  // per constraint
  int q_ = 0;     // active constraints
  int q_eq_ = 0;  // of which equalities (always the first q_eq_ positions)
  int iterations_ = 0;
};

bool GoldfarbIdnani::compute_step(int k) {
  const int q = q_, rest = n_ - q_;
  d_.noalias() = J_.transpose() * N_.col(k);
  z_.noalias() = J_.rightCols(rest) * d_.tail(rest);
  r_.head(q) = d_.head(q);
  R_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r_.head(q));
  return !(d_.tail(rest).norm() > kDependent * d_.norm());
}

void GoldfarbIdnani::add_constraint(int k) {
  // Bottom-up so that each rotation only mixes the two columns of J it concerns.
  for (int j = n_ - 1; j > q_; --j) {
    const Givens G(d_[j - 1], d_[j]);
    if (G.h == 0) continue;
    d_[j - 1] = G.h;
    d_[j] = 0;
    rotate_columns(J_, j - 1, j, G);
  }
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  active_[q_] = k;
  is_active_[k] = 1;
  ++q_;
}

void GoldfarbIdnani::drop_constraint(int l) {
  is_active_[active_[l]] = 0;
  // The multipliers shift down one place, including the one of the constraint being added (u[q]).
  for (int k = l; k < q_; ++k) u_[k] = u_[k + 1];
  for (int k = l; k + 1 < q_; ++k) {
    active_[k] = active_[k + 1];
    R_.col(k).head(k + 2) = R_.col(k + 1).head(k + 2);
  }
  --q_;
  // R is now upper Hessenberg from column l on; one rotation per column makes it triangular again.
  for (int k = l; k < q_; ++k) {
    const Givens G(R_(k, k), R_(k + 1, k));
    if (G.h == 0) continue;
    R_(k, k) = G.h;
    R_(k + 1, k) = 0;
    for (int c = k + 1; c < q_; ++c) {
      const double a = R_(k, c), b = R_(k + 1, c);
      R_(k, c) = G.c * a + G.s * b;
      R_(k + 1, c) = G.c * b - G.s * a;
    }
    rotate_columns(J_, k, k + 1, G);
  }
}

QpResult GoldfarbIdnani::finish(QpStatus status) {
  QpResult res;
  res.status = status;
  res.x = x_;
  res.iterations = iterations_;
  res.active = q_ - q_eq_;
  res.objective = 0.5 * x_.dot(p_.H.selfadjointView<Eigen::Lower>() * x_) + p_.g.dot(x_);
  res.y = Eigen::VectorXd::Zero(me_);
  res.lambda = Eigen::VectorXd::Zero(mi_);
  for (int j = 0; j < q_; ++j) {
    const int k = active_[j];
    if (k < me_)
      res.y[k] = eq_sign_[k] * u_[j];
    else
      res.lambda[k - me_] = u_[j];
  }
  return res;
}

QpResult GoldfarbIdnani::solve() {
  const int m = me_ + mi_;
  const double tol = o_.tolerance;

  // Preallocate everything the iterations touch.
  N_.resize(n_, m);
  // Guarded: a zero-row A or C may come with any column count (e.g. a default MatrixXd).
  if (me_ > 0) N_.leftCols(me_) = p_.A.transpose();
  if (mi_ > 0) N_.rightCols(mi_) = p_.C.transpose();
  rhs_.resize(m);
  rhs_.head(me_) = p_.b;
  rhs_.tail(mi_) = p_.d;
  norm_ = N_.colwise().norm().transpose();
  eq_sign_.assign(me_, 1.0);
  d_.resize(n_);
  z_.resize(n_);
  r_.resize(n_);
  u_ = Eigen::VectorXd::Zero(n_ + 1);
  slack_.resize(mi_);
  R_ = Eigen::MatrixXd::Zero(n_, n_);
  active_.assign(n_, -1);
  is_active_.assign(m, 0);
  x_ = Eigen::VectorXd::Zero(n_);

  const Eigen::LLT<Eigen::MatrixXd> llt(p_.H);
  if (n_ > 0) {
    const auto piv = llt.matrixLLT().diagonal();
    if (llt.info() != Eigen::Success || !piv.allFinite() ||
        piv.minCoeff() * piv.minCoeff() <= n_ * kSingularPivot * piv.maxCoeff() * piv.maxCoeff())
      return finish(QpStatus::kNotConvex);
  }
  if (!p_.g.allFinite() || !N_.allFinite() || !rhs_.allFinite())
    throw std::invalid_argument("solve_qp: non-finite g, A, b, C or d");

  // The unconstrained minimum, and J = L^-T (Q = I while nothing is active).
  x_ = -llt.solve(p_.g);
  J_.setIdentity(n_, n_);
  llt.matrixU().solveInPlace(J_);

  // Equality rows: each is added with a full step, which sets it exactly. Its sign is chosen so that
  // the row starts violated "below" (a'x < b), making the step length positive like an inequality's.
  for (int k = 0; k < me_; ++k) {
    if (!(norm_[k] > 0)) {  // 0 = b_k: satisfiable only if b_k is 0
      if (std::abs(rhs_[k]) > tol) return finish(QpStatus::kInfeasible);
      continue;
    }
    if (iterations_ >= o_.max_iterations) return finish(QpStatus::kMaxIterations);
    double s = N_.col(k).dot(x_) - rhs_[k];
    if (s > 0) {
      N_.col(k) = -N_.col(k);
      rhs_[k] = -rhs_[k];
      eq_sign_[k] = -1.0;
      s = -s;
    }
    if (compute_step(k)) {
      // Dependent on the rows already active: either redundant (already satisfied) or inconsistent.
      if (-s <= tol * norm_[k]) continue;
      return finish(QpStatus::kInfeasible);
    }
    const double t = -s / z_.dot(N_.col(k));
    x_.noalias() += t * z_;
    u_.head(q_).noalias() -= t * r_.head(q_);
    u_[q_] = t;
    add_constraint(k);
    ++iterations_;
  }
  q_eq_ = q_;

  for (;;) {
    // Step 1: the most violated inequality (violation measured per unit row norm).
    slack_.noalias() = N_.rightCols(mi_).transpose() * x_;
    slack_ -= rhs_.tail(mi_);
    int kp = -1;
    double worst = -tol;
    for (int i = 0; i < mi_; ++i) {
      const int k = me_ + i;
      if (is_active_[k]) continue;
      if (!(norm_[k] > 0)) {  // 0 >= d_i
        if (rhs_[k] > tol) return finish(QpStatus::kInfeasible);
        continue;
      }
      const double v = slack_[i] / norm_[k];
      if (v < worst) {
        worst = v;
        kp = k;
      }
    }
    if (kp < 0) return finish(QpStatus::kSolved);

    double s = slack_[kp - me_];
    u_[q_] = 0;  // multiplier of kp while it is being added
    // Step 2: move until kp is satisfied, dropping constraints whose multiplier reaches zero.
    for (;;) {
      if (iterations_ >= o_.max_iterations) return finish(QpStatus::kMaxIterations);
      const bool dependent = compute_step(kp);

      // Partial step: the largest t keeping the active inequality multipliers >= 0.
      double t1 = kInf;
      int l = -1;
      for (int j = q_eq_; j < q_; ++j) {
        if (r_[j] > 0) {
          const double t = u_[j] / r_[j];
          if (t < t1) {
            t1 = t;
            l = j;
          }
        }
      }
      // Full step: the t that satisfies kp (none when z = 0). Clamped at 0 in case rounding left
      // kp satisfied after a partial step.
      const double t2 = dependent ? kInf : std::max(0.0, -s / z_.dot(N_.col(kp)));

      if (l < 0 && dependent) return finish(QpStatus::kInfeasible);  // no dual step can help
      if (dependent) {
        // Step in the dual space only: trade l's multiplier for kp's, then drop l.
        u_.head(q_).noalias() -= t1 * r_.head(q_);
        u_[q_] += t1;
        u_[l] = 0;
        drop_constraint(l);
        ++iterations_;
        continue;
      }
      const double t = std::min(t1, t2);
      x_.noalias() += t * z_;
      u_.head(q_).noalias() -= t * r_.head(q_);
      u_[q_] += t;
      ++iterations_;
      if (t2 <= t1) {
        add_constraint(kp);
        break;
      }
      u_[l] = 0;
      drop_constraint(l);
      s = N_.col(kp).dot(x_) - rhs_[kp];
    }
  }
}

}  // namespace

QpResult solve_qp(const QpProblem& p, const QpOptions& o) {
  const auto n = p.H.rows();
  auto fail = [](const std::string& what) { throw std::invalid_argument("solve_qp: " + what); };
  if (p.H.cols() != n) fail("H is not square");
  if (p.g.size() != n) fail("g does not match H");
  if (p.A.rows() != p.b.size() || (p.A.rows() > 0 && p.A.cols() != n)) fail("A, b do not match H");
  if (p.C.rows() != p.d.size() || (p.C.rows() > 0 && p.C.cols() != n)) fail("C, d do not match H");
  return GoldfarbIdnani(p, o).solve();
}

}  // namespace sh::control
