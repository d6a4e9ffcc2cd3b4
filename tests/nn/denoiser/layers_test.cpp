// The layers of sh/nn/layers.h in int8, and which precisions a CPU can run (sh/nn/precision.h).
#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/nn/layers.h"
#include "sh/nn/precision.h"
#include "sh/testing/testing.h"

namespace sh::nn {
namespace {

// Max |a - b| over max |b|.
double relative_error(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max()).item<double>();
}

bool int8_usable() {
  for (const auto& p : precision_support())
    if (p.name == "int8") return p.usable;
  return false;
}

// After quantize_int8 a Linear and a dilated, padded Conv1d give their float output within
// int8 rounding (and not exactly: the int8 kernels ran), with autograd the float one exactly.
TEST(Int8Layers, LinearAndDilatedConvolutionGiveTheFloatOutputWithinRounding) {
  if (!int8_usable()) {
    EXPECT_SH_ERROR(require_precision("int8"), "--precision", "int8 cannot run here");
    return;
  }
  torch::manual_seed(3);
  Linear lin(256, 512);
  Conv1d conv(torch::nn::Conv1dOptions(96, 128, 3).dilation(3).padding(3));
  Conv1d point(torch::nn::Conv1dOptions(96, 40, 1));
  const torch::Tensor x = torch::randn({2, 7, 256}), s = torch::randn({1, 96, 32});
  torch::Tensor lin_f, conv_f, point_f;
  {
    torch::NoGradGuard no_grad;
    lin_f = lin(x);
    conv_f = conv(s);
    point_f = point(s);
  }
  quantize_int8(*lin);
  quantize_int8(*conv);
  quantize_int8(*point);
  torch::NoGradGuard no_grad;
  const torch::Tensor lin_q = lin(x), conv_q = conv(s), point_q = point(s);
  ASSERT_EQ(lin_q.sizes(), lin_f.sizes());
  ASSERT_EQ(conv_q.sizes(), conv_f.sizes());
  ASSERT_EQ(point_q.sizes(), point_f.sizes());
  for (const auto& [q, f, name] : {std::tuple{lin_q, lin_f, "linear"}, std::tuple{conv_q, conv_f, "conv k3 d3"},
                                   std::tuple{point_q, point_f, "conv k1"}}) {
    const double e = relative_error(q, f);
    std::printf("%s: int8 against float, max error %.4f of the largest output\n", name, e);
    EXPECT_LT(e, 0.03) << name;
    EXPECT_GT(e, 1e-6) << name << ": the int8 kernels should round";
  }
  {
    torch::GradMode::set_enabled(true);
    const torch::Tensor g = conv(s);
    torch::GradMode::set_enabled(false);
    EXPECT_TRUE(torch::allclose(g.detach(), conv_f, 1e-5, 1e-5)) << "with autograd the float weights run";
  }
}

const char* kZen5 =
    "fpu sse4_2 avx avx2 fma avx512f avx512dq avx512cd avx512bw avx512vl avx512_vnni avx512_bf16 avx_vnni";

TEST(Precision, Bf16NeedsTheAvx512SubsetsAndTheRefusalNamesWhatWorks) {
  const CpuFeatures avx2 = parse_cpu_flags("fpu sse4_2 avx avx2 fma");
  try {
    require_precision("bf16", avx2);
    FAIL() << "bf16 accepted without AVX-512";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), "--precision");
    const std::string m = e.problem();
    EXPECT_NE(m.find("needs AVX512BW, AVX512VL, AVX512DQ"), std::string::npos) << m;
    EXPECT_NE(m.find("the CPU has AVX2 FMA"), std::string::npos) << m;
    EXPECT_NE(m.find("Use --precision fp32"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(require_precision("fp32", avx2));
  EXPECT_NO_THROW(require_precision("bf16", parse_cpu_flags(kZen5)));
  // Capped at AVX512_CORE, bf16 runs but without native dot products.
  const auto capped = precision_support(parse_cpu_flags(kZen5, "AVX512_CORE"));
  ASSERT_EQ(capped.size(), 3u);
  EXPECT_TRUE(capped[1].usable);
  EXPECT_NE(capped[1].detail.find("without AVX512_BF16"), std::string::npos) << capped[1].detail;
  EXPECT_SH_ERROR(require_precision("fp16", avx2), "--precision", "unknown precision 'fp16' (fp32, bf16, int8)");
  EXPECT_SH_ERROR(require_precision("int8", std::string("cuda"), parse_cpu_flags(kZen5)), "--precision", "CPU only");
  // Off the CPU the CPU's features do not matter.
  EXPECT_NO_THROW(require_precision("bf16", std::string("cuda"), avx2));
  EXPECT_SH_ERROR(require_precision("fp16", std::string("cuda"), avx2), "--precision", "unknown precision");
  // int8 needs AVX2: a CPU with SSE only has fp32 alone.
  EXPECT_SH_ERROR(require_precision("int8", parse_cpu_flags("fpu sse4_2")), "--precision", "Use --precision fp32 (");
}

}  // namespace
}  // namespace sh::nn
