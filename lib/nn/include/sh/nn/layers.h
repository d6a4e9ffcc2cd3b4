// The layers the denoiser and the RVQ decoders are built of: torch::nn::Linear and Conv1d with
// the same parameters and names, whose forward takes libtorch 1.13's fastest CPU kernel for
// their shapes (batch 1 at generation), and which can run in int8 after quantize_int8(). Each
// computes what torch's own module computes; they differ in which kernel runs, measured with
// `bench_gen --profile`:
//   Linear      flattens to 2-D and calls addmm: on 3-D/4-D input libtorch 1.13 runs mm and a
//               separate bias add_ (one extra pass over the output per layer)
//   Conv1d      oneDNN directly in inference (no autograd, no forward-mode dual): for batch 1
//               and short sequences 1.13's heuristic picks its own im2col / dilated kernels,
//               1.5-5x slower on the RVQ decoders' (1, 512, 32) convolutions
//   layer_norm  in float for bfloat16 input: 1.13's bfloat16 LayerNorm kernel takes 120-140 us
//               on a (96, 256) input, float with both casts 37 us
// int8 (generate --precision int8): weights quantised per output channel once, activations per
// call (libtorch's quantized::linear_dynamic on its oneDNN engine, the int8 kernels that AVX2
// runs fast; Debian's libtorch has no FBGEMM). A convolution runs as that product over its
// unfolded taps. Only in inference: with autograd on, the float weights run as before.
// Includes torch/torch.h, as denoiser.h and rvq.h (whose modules are made of these).
#pragma once

#include <torch/torch.h>

namespace sh::nn {

// Weights packed for libtorch's dynamically quantised int8 product: y = x w^T + b with x float
// (N, in), w the float weights as (out, in). Empty until pack().
struct Int8Product {
  void pack(const torch::Tensor& weight, const torch::Tensor& bias);
  bool packed() const { return !params.isNone(); }
  torch::Tensor apply(const torch::Tensor& x) const;  // (N, in) float -> (N, out) float
  torch::IValue params;
  bool reduce_range = false;  // 7-bit activations: CPUs without VNNI saturate 8-bit pair sums
};

struct LinearImpl : torch::nn::LinearImpl {
  using torch::nn::LinearImpl::LinearImpl;
  torch::Tensor forward(const torch::Tensor& x);
  Int8Product int8;
};
TORCH_MODULE(Linear);

struct Conv1dImpl : torch::nn::Conv1dImpl {
  using torch::nn::Conv1dImpl::Conv1dImpl;
  torch::Tensor forward(const torch::Tensor& x);
  // The same convolution with `padding` zeros on each side instead of the configured ones
  // (stride 1 and zero padding only): a stream passes 0 and keeps the context itself.
  torch::Tensor forward_padded(const torch::Tensor& x, int64_t padding);
  Int8Product int8;  // over the unfolded taps (stride 1 and zero padding only)
};
TORCH_MODULE(Conv1d);

// Packs every Linear and stride-1 Conv1d of this file under `root` for int8 inference.
void quantize_int8(torch::nn::Module& root);

torch::Tensor layer_norm(torch::nn::LayerNorm m, const torch::Tensor& x);

}  // namespace sh::nn
