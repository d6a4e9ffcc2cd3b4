// The box QP against the KKT conditions, on random problems.
#include <random>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "sh/retarget/box_qp.h"

namespace {

TEST(BoxQp, UnconstrainedIsTheNewtonStep) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  const int N = 35;
  Eigen::MatrixXd A(N, N);
  for (int i = 0; i < N * N; ++i) A.data()[i] = n(rng);
  Eigen::MatrixXd H = A.transpose() * A + 0.5 * Eigen::MatrixXd::Identity(N, N);
  Eigen::VectorXd g(N);
  for (int i = 0; i < N; ++i) g[i] = n(rng);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(N, -1e9), hi = Eigen::VectorXd::Constant(N, 1e9);
  sh::retarget::BoxQp qp(N);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(N);
  ASSERT_GE(qp.solve(H, g, lo, hi, &x), 1);
  const Eigen::VectorXd ref = H.ldlt().solve(g);
  EXPECT_LE((x - ref).cwiseAbs().maxCoeff(), 1e-9 * (1 + ref.cwiseAbs().maxCoeff()));
}

TEST(BoxQp, SatisfiesKktOnRandomBoxes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int N = 35;
  sh::retarget::BoxQp qp(N);
  int active_total = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd A(12, N);  // rank-deficient task part, as in the IK, plus damping
    for (int i = 0; i < A.size(); ++i) A.data()[i] = n(rng);
    Eigen::MatrixXd H = A.transpose() * A + (0.5 + u(rng)) * Eigen::MatrixXd::Identity(N, N);
    Eigen::VectorXd g(N), lo(N), hi(N);
    for (int i = 0; i < N; ++i) {
      g[i] = 3 * n(rng);
      lo[i] = -u(rng);
      hi[i] = u(rng);
      if (i < 6) { lo[i] = -1e300; hi[i] = 1e300; }  // the free base
    }
    Eigen::VectorXd x = Eigen::VectorXd::Zero(N);
    ASSERT_GE(qp.solve(H, g, lo, hi, &x), 0);
    const Eigen::VectorXd grad = H * x - g;
    for (int i = 0; i < N; ++i) {
      ASSERT_GE(x[i], lo[i]);
      ASSERT_LE(x[i], hi[i]);
      if (x[i] <= lo[i]) {
        EXPECT_GE(grad[i], -1e-9) << trial << " " << i;
        ++active_total;
      } else if (x[i] >= hi[i]) {
        EXPECT_LE(grad[i], 1e-9) << trial << " " << i;
        ++active_total;
      } else {
        EXPECT_NEAR(grad[i], 0.0, 1e-9) << trial << " " << i;
      }
    }
  }
  EXPECT_GT(active_total, 200);  // the boxes did bind
}

TEST(BoxQp, ReportsAnIndefiniteMatrix) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  H(1, 1) = -1;
  const Eigen::VectorXd g = Eigen::VectorXd::Ones(3), lo = -Eigen::VectorXd::Ones(3) * 1e9, hi = -lo;
  sh::retarget::BoxQp qp(3);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(qp.solve(H, g, lo, hi, &x), -1);
}

}  // namespace
