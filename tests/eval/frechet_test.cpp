// The Frechet distance: closed forms, invariants, and an independent reference (scipy's sqrtm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "sh/eval/frechet.h"
#include "sh/io/npy.h"
#include "sh/testing/testing.h"

namespace fs = std::filesystem;
using sh::eval::FrechetOptions;
using sh::eval::Gaussian;
using sh::motion::RowMatrixXd;

namespace {

// A random covariance of rank `rank` (< d: singular, as FGD's are for short test sets).
Eigen::MatrixXd random_cov(int d, int rank, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd a(d, rank);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < rank; ++j) a(i, j) = g(*rng);
  return a * a.transpose() / rank;
}

Gaussian random_gaussian(int d, int rank, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Gaussian out;
  out.mean = Eigen::VectorXd(d);
  for (int i = 0; i < d; ++i) out.mean(i) = g(*rng);
  out.cov = random_cov(d, rank, rng);
  out.count = 100;
  return out;
}

}  // namespace

TEST(EvalFrechet, DiagonalCovariancesHaveTheClosedForm) {
  // Commuting covariances: FD = |dmu|^2 + sum (sqrt(a_i) - sqrt(b_i))^2.
  Gaussian a, b;
  a.mean = Eigen::Vector3d(1, 2, 3);
  b.mean = Eigen::Vector3d(0, 2, 5);
  a.cov = Eigen::Vector3d(4, 1, 0.25).asDiagonal();
  b.cov = Eigen::Vector3d(1, 9, 0.0).asDiagonal();
  const double expected = 1 + 4 + (2 - 1) * (2 - 1) + (1 - 3) * (1 - 3) + 0.25;
  EXPECT_NEAR(sh::eval::frechet_distance(a, b), expected, 1e-12);
}

TEST(EvalFrechet, ZeroForIdenticalSetsAndSymmetric) {
  std::mt19937 rng(1);
  for (int rank : {3, 20, 40}) {
    const Gaussian a = random_gaussian(40, rank, &rng), b = random_gaussian(40, rank, &rng);
    EXPECT_NEAR(sh::eval::frechet_distance(a, a), 0.0, 1e-9 * a.cov.trace()) << rank;
    const double ab = sh::eval::frechet_distance(a, b), ba = sh::eval::frechet_distance(b, a);
    EXPECT_GT(ab, 0.0);
    EXPECT_NEAR(ab, ba, 1e-9 * ab) << rank;
  }
  // From features: the same set twice gives 0; a shifted copy gives the squared shift.
  std::normal_distribution<double> g(0.0, 1.0);
  RowMatrixXd f(300, 8);
  for (int i = 0; i < f.size(); ++i) f.data()[i] = g(rng);
  EXPECT_NEAR(sh::eval::frechet_distance(f, f), 0.0, 1e-10);
  RowMatrixXd shifted = f;
  shifted.col(2).array() += 0.5;
  EXPECT_NEAR(sh::eval::frechet_distance(f, shifted), 0.25, 1e-9);
}

TEST(EvalFrechet, FitGaussianIsNumpyCov) {
  RowMatrixXd f(4, 2);
  f << 1, 2, 3, 4, 5, 7, 2, 0;
  const Gaussian g = sh::eval::fit_gaussian(f);
  EXPECT_NEAR(g.mean(0), 2.75, 1e-15);
  EXPECT_NEAR(g.mean(1), 3.25, 1e-15);
  // np.cov([[1,3,5,2],[2,4,7,0]]) = [[35/12, 53/12], [53/12, 107/12]]
  EXPECT_NEAR(g.cov(0, 0), 35.0 / 12.0, 1e-12);
  EXPECT_NEAR(g.cov(0, 1), 53.0 / 12.0, 1e-12);
  EXPECT_NEAR(g.cov(1, 0), 53.0 / 12.0, 1e-12);
  EXPECT_NEAR(g.cov(1, 1), 107.0 / 12.0, 1e-12);
  EXPECT_EQ(g.count, 4);
}

TEST(EvalFrechet, OffsetIsAddedToBothDiagonals) {
  Gaussian a, b;
  a.mean = b.mean = Eigen::Vector2d::Zero();
  a.cov = Eigen::Vector2d(1, 0).asDiagonal();
  b.cov = Eigen::Vector2d(4, 0).asDiagonal();
  FrechetOptions o;
  o.diagonal_offset = 1e-6;
  const double expected = std::pow(std::sqrt(1 + 1e-6) - std::sqrt(4 + 1e-6), 2);
  EXPECT_NEAR(sh::eval::frechet_distance(a, b, o), expected, 1e-12);
}

TEST(EvalFrechet, RejectsBadInput) {
  std::mt19937 rng(2);
  const Gaussian a = random_gaussian(4, 4, &rng), b = random_gaussian(5, 5, &rng);
  EXPECT_THROW(sh::eval::frechet_distance(a, b), std::invalid_argument);
  Gaussian nan = a;
  nan.cov(1, 1) = std::nan("");
  EXPECT_THROW(sh::eval::frechet_distance(a, nan), std::invalid_argument);
  EXPECT_THROW(sh::eval::fit_gaussian(RowMatrixXd(1, 3)), std::invalid_argument);
  EXPECT_THROW(sh::eval::frechet_distance(RowMatrixXd::Zero(5, 3), RowMatrixXd::Zero(5, 4)), std::invalid_argument);
}

// The check: equal to scipy.linalg.sqrtm's route (as the reference code computes it)
// within 1e-6 relative on random covariance pairs, full-rank and singular.
TEST(EvalFrechet, MatchesScipySqrtm) {
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (std::system((python + " -c 'import numpy, scipy.linalg' >/dev/null 2>&1").c_str()) != 0) {
    GTEST_SKIP() << "needs python3 with numpy and scipy";
  }
  const fs::path dir = sh::testing::temp_dir("frechet_scipy");
  std::mt19937 rng(3);
  struct Case { int d, rank_a, rank_b; };
  const std::vector<Case> cases{{2, 2, 2}, {8, 8, 8}, {32, 32, 32}, {64, 64, 64}, {64, 40, 64}, {240, 240, 240}, {240, 200, 240}};
  std::vector<double> ours;
  sh::io::NpzMembers members;
  for (size_t i = 0; i < cases.size(); ++i) {
    const Gaussian a = random_gaussian(cases[i].d, cases[i].rank_a, &rng);
    const Gaussian b = random_gaussian(cases[i].d, cases[i].rank_b, &rng);
    ours.push_back(sh::eval::frechet_distance(a, b));
    const std::string k = std::to_string(i);
    members["mu_a" + k] = sh::io::make_vector(std::vector<double>(a.mean.data(), a.mean.data() + a.mean.size()), sh::io::DType::kF8);
    members["mu_b" + k] = sh::io::make_vector(std::vector<double>(b.mean.data(), b.mean.data() + b.mean.size()), sh::io::DType::kF8);
    members["cov_a" + k] = sh::io::make_array(RowMatrixXd(a.cov), sh::io::DType::kF8);
    members["cov_b" + k] = sh::io::make_array(RowMatrixXd(b.cov), sh::io::DType::kF8);
  }
  sh::io::write_npz(dir / "cases.npz", members);
  const fs::path script = fs::path(__FILE__).parent_path() / "frechet_reference.py";
  const std::string cmd = python + " '" + script.string() + "' '" + (dir / "cases.npz").string() + "' " +
                          std::to_string(cases.size()) + " > '" + (dir / "ref.txt").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir / "ref.txt");
  for (size_t i = 0; i < cases.size(); ++i) {
    double ref = 0.0;
    ASSERT_TRUE(in >> ref) << "reference printed too few values";
    const double rel = std::fabs(ours[i] - ref) / std::fabs(ref);
    std::cout << "d " << cases[i].d << " ranks " << cases[i].rank_a << "/" << cases[i].rank_b << ": ours " << ours[i]
              << ", scipy " << ref << ", relative difference " << rel << "\n";
    EXPECT_LT(rel, 1e-6) << "case " << i;
  }
}
