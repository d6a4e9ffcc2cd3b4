// The module calls of the denoiser and the RVQ decoders, routed to libtorch 1.13's fastest CPU
// kernel for their shapes (batch 1 at generation). Each computes what the module's own forward
// computes; they differ only in which kernel runs, measured with `bench_gen --profile`:
//   linear      flattens to 2-D and calls addmm: on 3-D/4-D input libtorch 1.13 runs mm and a
//               separate bias add_ (one extra pass over the output per layer)
//   layer_norm  in float for bfloat16 input: 1.13's bfloat16 LayerNorm kernel takes 120-140 us
//               on a (96, 256) input, float with both casts 37 us
//   conv1d      oneDNN directly in inference (no autograd, no forward-mode dual): for batch 1
//               and short sequences 1.13's heuristic picks its own im2col / dilated kernels,
//               1.5-5x slower on the RVQ decoders' (1, 512, 32) convolutions
// Private to lib/nn (includes torch).
#pragma once

#include <torch/torch.h>

namespace sh::nn {

// The modules are taken by holder (a shared pointer), as the members they are.
torch::Tensor linear(torch::nn::Linear m, const torch::Tensor& x);
torch::Tensor layer_norm(torch::nn::LayerNorm m, const torch::Tensor& x);
torch::Tensor conv1d(torch::nn::Conv1d m, const torch::Tensor& x);

}  // namespace sh::nn
