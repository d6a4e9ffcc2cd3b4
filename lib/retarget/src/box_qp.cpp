#include "sh/retarget/box_qp.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace sh::retarget {

void BoxQp::resize(int n) {
  n_ = n;
  grad_.resize(n);
  dir_.resize(n);
  trial_.resize(n);
  hx_.resize(n);
  free_.resize(n);
  M_.resize(n, n);
  rhs_.resize(n);
}

double BoxQp::objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& x) {
  hx_.noalias() = H.selfadjointView<Eigen::Lower>() * x;
  return 0.5 * x.dot(hx_) - g.dot(x);
}

int BoxQp::solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi, Eigen::VectorXd* xp, int max_iterations) {
  Eigen::VectorXd& x = *xp;
  const int n = n_;
  for (int i = 0; i < n; ++i) x[i] = std::min(std::max(x[i], lo[i]), hi[i]);
  double f = objective(H, g, x);
  int it = 0;
  for (; it < max_iterations; ++it) {
    // Gradient (H x was left in hx_ by objective()).
    grad_ = hx_ - g;
    // Clamped: at a bound with the gradient pushing outwards. The rest are free.
    int nf = 0;
    for (int i = 0; i < n; ++i) {
      const bool at_lo = x[i] <= lo[i] && grad_[i] > 0;
      const bool at_hi = x[i] >= hi[i] && grad_[i] < 0;
      if (!(at_lo || at_hi)) free_[nf++] = i;
    }
    // Optimal when the free gradient vanishes (relative to the size of the terms).
    double gmax = 0, scale = 1e-300;
    for (int k = 0; k < nf; ++k) gmax = std::max(gmax, std::abs(grad_[free_[k]]));
    for (int i = 0; i < n; ++i) scale = std::max(scale, std::abs(g[i]) + std::abs(hx_[i]));
    if (nf == 0 || gmax <= 1e-13 * scale) break;
    // Cholesky of H_FF, in place in the top-left nf x nf of M_ (Eigen's blocked LLT on a
    // Ref: no allocation), then the Newton direction on the free set: H_FF d = -grad_F.
    for (int b = 0; b < nf; ++b) {
      for (int a = b; a < nf; ++a) {
        const int ia = free_[a], ib = free_[b];
        M_(a, b) = ia >= ib ? H(ia, ib) : H(ib, ia);
      }
    }
    Eigen::Ref<Eigen::MatrixXd> Mf = M_.topLeftCorner(nf, nf);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(Mf);
    if (llt.info() != Eigen::Success) return -1;
    for (int a = 0; a < nf; ++a) rhs_[a] = -grad_[free_[a]];
    auto r = rhs_.head(nf);
    llt.solveInPlace(r);
    dir_.setZero();
    for (int a = 0; a < nf; ++a) dir_[free_[a]] = rhs_[a];
    // Projected line search (Armijo on the projected step).
    double step = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 30; ++ls) {
      for (int i = 0; i < n; ++i) trial_[i] = std::min(std::max(x[i] + step * dir_[i], lo[i]), hi[i]);
      const double ft = objective(H, g, trial_);
      const double expected = grad_.dot(trial_ - x);
      if (ft <= f + 0.1 * expected + 1e-15 * std::abs(f)) {
        accepted = true;
        const bool moved = (trial_ - x).cwiseAbs().maxCoeff() > 0;
        x = trial_;
        f = ft;
        if (!moved) return it + 1;
        break;
      }
      step *= 0.5;
    }
    if (!accepted) {
      hx_.noalias() = H.selfadjointView<Eigen::Lower>() * x;
      break;
    }
  }
  return it;
}

}  // namespace sh::retarget
