#include "sh/motion/normalize.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sh::motion {
namespace {

RowMatrixXd random_data(int T, int D, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  RowMatrixXd x(T, D);
  for (int t = 0; t < T; ++t) {
    for (int d = 0; d < D; ++d) x(t, d) = (d + 1) * g(rng) + 10.0 * d;  // varied scales
  }
  return x;
}

TEST(MotionNormalize, KnownStatistics) {
  RowMatrixXd x(4, 2);
  x << 1, 5,  //
      2, 5,   //
      3, 5,   //
      6, 5;
  const NormStats s = compute_norm_stats(x, 1e-6);
  ASSERT_EQ(s.dims(), 2);
  EXPECT_DOUBLE_EQ(s.mean(0), 3.0);
  // Population std: sqrt(((-2)^2 + 1 + 0 + 9) / 4) = sqrt(3.5), not the sample std sqrt(14/3).
  EXPECT_DOUBLE_EQ(s.std(0), std::sqrt(3.5));
  EXPECT_DOUBLE_EQ(s.mean(1), 5.0);
  EXPECT_EQ(s.std(1), 1e-6);  // constant column floored
  const RowMatrixXd n = normalize(x, s);
  EXPECT_TRUE(n.allFinite());
  EXPECT_TRUE((n.col(1).array() == 0.0).all());
}

TEST(MotionNormalize, SmallVarianceOnLargeMean) {
  // A jaw-like channel: std 1e-5 on a mean near 1; a one-pass formula would lose it.
  RowMatrixXd x(1000, 1);
  for (int t = 0; t < 1000; ++t) x(t, 0) = 0.9999 + ((t % 2) ? 1e-5 : -1e-5);
  const NormStats s = compute_norm_stats(x);
  EXPECT_NEAR(s.std(0), 1e-5, 1e-14);
}

TEST(MotionNormalize, RoundTripAndUnitMoments) {
  const RowMatrixXd x = random_data(500, 6, 1);
  const NormStats s = compute_norm_stats(x);
  const RowMatrixXd n = normalize(x, s);
  for (int d = 0; d < 6; ++d) {
    EXPECT_NEAR(n.col(d).mean(), 0.0, 1e-12);
    EXPECT_NEAR(std::sqrt(n.col(d).squaredNorm() / n.rows()), 1.0, 1e-12);
  }
  EXPECT_LT((denormalize(n, s) - x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MotionNormalize, ManyClipsEqualTheirConcatenation) {
  const RowMatrixXd a = random_data(100, 4, 2), b = random_data(37, 4, 3);
  RowMatrixXd ab(137, 4);
  ab << a, b;
  const NormStats s1 = compute_norm_stats(std::vector<const RowMatrixXd*>{&a, &b});
  const NormStats s2 = compute_norm_stats(ab);
  EXPECT_LT((s1.mean - s2.mean).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((s1.std - s2.std).cwiseAbs().maxCoeff(), 1e-12);
  // ... and differ from either clip alone.
  EXPECT_GT((compute_norm_stats(a).mean - s2.mean).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(MotionNormalize, SelectColumns) {
  const RowMatrixXd x = random_data(50, 5, 4);
  const NormStats s = compute_norm_stats(x);
  const NormStats sub = select_columns(s, {4, 1});
  ASSERT_EQ(sub.dims(), 2);
  EXPECT_EQ(sub.mean(0), s.mean(4));
  EXPECT_EQ(sub.std(0), s.std(4));
  EXPECT_EQ(sub.mean(1), s.mean(1));
  EXPECT_EQ(sub.std(1), s.std(1));
  // Normalising a column subset with the subset statistics equals slicing the full result.
  RowMatrixXd xs(50, 2);
  xs << x.col(4), x.col(1);
  const RowMatrixXd full = normalize(x, s);
  const RowMatrixXd part = normalize(xs, sub);
  EXPECT_EQ(RowMatrixXd(part.col(0)), RowMatrixXd(full.col(4)));
  EXPECT_EQ(RowMatrixXd(part.col(1)), RowMatrixXd(full.col(1)));
  EXPECT_THROW(select_columns(s, {5}), std::invalid_argument);
  EXPECT_THROW(select_columns(s, {-1}), std::invalid_argument);
}

TEST(MotionNormalize, RejectsBadInput) {
  const RowMatrixXd a = random_data(10, 3, 5), b = random_data(10, 4, 6);
  EXPECT_THROW(compute_norm_stats(std::vector<const RowMatrixXd*>{&a, &b}), std::invalid_argument);
  EXPECT_THROW(compute_norm_stats(std::vector<const RowMatrixXd*>{}), std::invalid_argument);
  EXPECT_THROW(compute_norm_stats(RowMatrixXd(0, 3)), std::invalid_argument);
  const NormStats s = compute_norm_stats(a);
  EXPECT_THROW(normalize(b, s), std::invalid_argument);
  EXPECT_THROW(denormalize(b, s), std::invalid_argument);
  NormStats zero = s;
  zero.std(1) = 0.0;
  EXPECT_THROW(normalize(a, zero), std::invalid_argument);
}

}  // namespace
}  // namespace sh::motion
