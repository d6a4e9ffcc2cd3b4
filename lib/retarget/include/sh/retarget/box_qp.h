// A small dense box-constrained QP: minimise 1/2 x'Hx - g'x subject to lo <= x <= hi, H SPD.
// Projected Newton with an exact free-set solve (Cholesky of H restricted to the free set) and
// an Armijo line search along the projected path, the method of MuJoCo's mju_boxQP (Bertsekas
// 1982). The IK's QP has only box constraints (joint-limit boxes on the step), so this solves
// it exactly, as GMR's daqp does. Sized once; solve() does not allocate.
#pragma once

#include <Eigen/Core>

namespace sh::retarget {

class BoxQp {
 public:
  explicit BoxQp(int n = 0) { resize(n); }
  void resize(int n);
  int size() const { return n_; }

  // x: in/out (the start is projected onto the box first). Returns the iterations used
  // (0 when the start was optimal already), or -1 if H restricted to the free set was not
  // positive definite.
  int solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
            const Eigen::VectorXd& hi, Eigen::VectorXd* x, int max_iterations = 50);

 private:
  double objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& x);
  int n_ = 0;
  Eigen::VectorXd grad_, dir_, trial_, hx_;
  Eigen::VectorXi free_;
  Eigen::MatrixXd M_;  // H on the free set, factorised in place (top-left nf x nf)
  Eigen::VectorXd rhs_;
};

}  // namespace sh::retarget
