// The numeric precisions the generator's networks (the denoiser and the RVQ decoders) can run
// in, and which of them this CPU supports (torch-free).
//   fp32  everywhere
//   bf16  weights and activations in bfloat16 on oneDNN's kernels. libtorch 1.13 refuses them
//         without AVX512BW, AVX512VL and AVX512DQ ("mkldnn_convolution: bf16 path needs ...");
//         with AVX512_BF16 (or AMX_BF16) the dot products are native, without it oneDNN
//         converts and bf16 gains little
//   int8  weights quantised per output channel, activations per call, float between the
//         products (layers.h); oneDNN's int8 kernels, fast from AVX2 on (VNNI faster)
#pragma once

#include <string>
#include <vector>

#include "sh/core/cpu.h"

namespace sh::nn {

struct PrecisionSupport {
  std::string name;  // "fp32", "bf16", "int8"
  bool usable = false;
  std::string detail;  // which kernels run it here, or which features are missing
};

// Whether this libtorch has the oneDNN quantized engine that int8 runs on.
bool has_onednn_int8();

// Every precision, in the order above, for a CPU with these features.
std::vector<PrecisionSupport> precision_support(const CpuFeatures& cpu = cpu_features());

// sh::Error("--precision", ...) when `precision` is not a precision, or cannot run on `cpu`:
// the message names the missing CPU features and the precisions that will work.
void require_precision(const std::string& precision, const CpuFeatures& cpu = cpu_features());
// The same for networks on `device` ("cpu", "cuda", ...): int8 is the CPU's only.
void require_precision(const std::string& precision, const std::string& device,
                       const CpuFeatures& cpu = cpu_features());

}  // namespace sh::nn
