// libtorch must run on OpenBLAS (../shared/reference/stack-feasibility.md: the reference BLAS
// makes a transformer forward ~20x slower) and with more than its default single thread.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "sh/core/runtime.h"

TEST(TorchRuntime, MatmulRunsOnOpenBlas) {
  sh::init_process(2);
  torch::set_num_threads(2);
  const auto a = torch::randn({256, 256});
  const auto b = torch::randn({256, 256});
  const auto c = torch::mm(a, b);
  // Compare with a float64 product computed row by row (no BLAS call of the same kind).
  const auto expected = (a.to(torch::kFloat64).unsqueeze(2) * b.to(torch::kFloat64).unsqueeze(0)).sum(1);
  EXPECT_LT((c.to(torch::kFloat64) - expected).abs().max().item<double>(), 1e-3);
  // After libtorch has done a GEMM, the BLAS mapped into the process is the one it used.
  const sh::BlasInfo blas = sh::loaded_blas();
  EXPECT_EQ(blas.kind, "openblas") << blas.path;
  EXPECT_EQ(torch::get_num_threads(), 2);
}
