#include "sh/nn/layers.h"

#include <ATen/core/dispatch/Dispatcher.h>

#include <mutex>
#include <stdexcept>

#include "sh/core/cpu.h"
#include "sh/nn/precision.h"

namespace sh::nn {
namespace {

// Inference on float input, where an int8 product may stand in for the float one.
bool int8_applies(const Int8Product& p, const torch::Tensor& x) {
  return p.packed() && x.scalar_type() == torch::kFloat && x.device().is_cpu() && !torch::GradMode::is_enabled() &&
         !x._fw_grad(0).defined();
}

c10::OperatorHandle op(const char* name) { return c10::Dispatcher::singleton().findSchemaOrThrow(name, ""); }

}  // namespace

void Int8Product::pack(const torch::Tensor& weight, const torch::Tensor& bias) {
  if (!has_onednn_int8()) throw std::runtime_error("int8: this libtorch has no oneDNN quantized engine");
  c10::InferenceMode off(false);
  torch::NoGradGuard no_grad;
  const torch::Tensor w = weight.detach().to(torch::kFloat).contiguous();
  // Symmetric per output channel: each row keeps its own range.
  const torch::Tensor scales = (w.abs().amax(1) / 127.0).clamp_min(1e-12).to(torch::kDouble);
  const torch::Tensor wq =
      torch::quantize_per_channel(w, scales, torch::zeros({w.size(0)}, torch::kLong), 0, torch::kQInt8);
  // The engine is process-wide in libtorch; packing picks it (under a lock: generators may load
  // from several threads), and the packed weights then run on it whatever is set later.
  static std::mutex engine_mutex;
  static const c10::OperatorHandle prepack = op("quantized::linear_prepack");
  c10::optional<torch::Tensor> b;
  if (bias.defined()) b = bias.detach().to(torch::kFloat).contiguous();
  torch::jit::Stack stack{wq, b};
  {
    const std::lock_guard<std::mutex> lock(engine_mutex);
    at::globalContext().setQEngine(at::QEngine::ONEDNN);
    prepack.callBoxed(&stack);
  }
  params = stack.at(0);
  const CpuFeatures& cpu = cpu_features();
  reduce_range = !(cpu.avx512_vnni || cpu.avx_vnni || cpu.amx_int8);
}

torch::Tensor Int8Product::apply(const torch::Tensor& x) const {
  static const c10::OperatorHandle dynamic = op("quantized::linear_dynamic");
  torch::jit::Stack stack{x.contiguous(), params, reduce_range};
  dynamic.callBoxed(&stack);
  return stack.at(0).toTensor();
}

torch::Tensor LinearImpl::forward(const torch::Tensor& x) {
  const bool in_int8 = int8_applies(int8, x);
  if (!in_int8 && (x.dim() <= 2 || !bias.defined())) return torch::nn::LinearImpl::forward(x);
  auto sizes = x.sizes().vec();
  sizes.back() = weight.size(0);
  const torch::Tensor x2 = x.reshape({-1, x.size(-1)});
  return (in_int8 ? int8.apply(x2) : torch::addmm(bias, x2, weight.t())).view(sizes);
}

namespace {

// Inference on the CPU in float or bfloat16 with zero padding of a given size: oneDNN directly.
bool onednn_applies(const torch::nn::detail::ConvNdOptions<1>& o, const torch::Tensor& x) {
  const auto dtype = x.scalar_type();
  return !torch::GradMode::is_enabled() && !x._fw_grad(0).defined() && x.device().is_cpu() && at::hasMKLDNN() &&
         (dtype == torch::kFloat || dtype == torch::kBFloat16) &&
         c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode());
}

// The explicit padding of a convolution that forward_padded can run (stride 1, one group, zero
// padding given as a size), or null.
const torch::ExpandingArray<1>* same_form_padding(const torch::nn::detail::ConvNdOptions<1>& o) {
  const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&o.padding());
  const bool same_form =
      o.stride()->at(0) == 1 && o.groups() == 1 && c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode());
  return same_form ? padding : nullptr;
}

}  // namespace

torch::Tensor Conv1dImpl::forward(const torch::Tensor& x) {
  if (const auto* p = same_form_padding(options)) return forward_padded(x, (**p)[0]);
  const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&options.padding());
  if (!padding || !onednn_applies(options, x)) return torch::nn::Conv1dImpl::forward(x);
  c10::optional<torch::Tensor> b;  // strided (the encoders' downsampling): oneDNN, never int8
  if (bias.defined()) b = bias;
  return at::mkldnn_convolution(x.contiguous(), weight, b, *padding, *options.stride(), *options.dilation(),
                                options.groups());
}

torch::Tensor Conv1dImpl::forward_padded(const torch::Tensor& x, int64_t p) {
  if (int8_applies(int8, x)) {
    // (B, C, T) -> time-major (B, T + 2p, C); the taps side by side give (B * T_out, k C), the
    // order of the packed weight's (out, k, C) rows. The output is time-major too, seen as
    // (B, out, T): a chain of these convolutions (with ReLUs and sums between, which keep the
    // layout) then never transposes its activations.
    const int64_t k = options.kernel_size()->at(0), d = options.dilation()->at(0);
    const int64_t B = x.size(0), C = x.size(1), T = x.size(2) + 2 * p - d * (k - 1);
    const torch::Tensor xt = p > 0 ? torch::constant_pad_nd(x.transpose(1, 2), {0, 0, p, p}) : x.transpose(1, 2);
    if (k == 1) return int8.apply(xt.reshape({B * T, C})).view({B, T, -1}).transpose(1, 2);
    std::vector<torch::Tensor> taps;
    for (int64_t j = 0; j < k; ++j) taps.push_back(xt.narrow(1, j * d, T));
    return int8.apply(torch::cat(taps, 2).view({B * T, k * C})).view({B, T, -1}).transpose(1, 2);
  }
  if (!onednn_applies(options, x)) return torch::conv1d(x, weight, bias, 1, p, options.dilation()->at(0), 1);
  c10::optional<torch::Tensor> b;
  if (bias.defined()) b = bias;
  return at::mkldnn_convolution(x.contiguous(), weight, b, {p}, {1}, *options.dilation(), 1);
}

void quantize_int8(torch::nn::Module& root) {
  for (const auto& m : root.modules(/*include_self=*/true)) {
    if (auto* l = dynamic_cast<LinearImpl*>(m.get())) {
      l->int8.pack(l->weight, l->bias);
    } else if (auto* c = dynamic_cast<Conv1dImpl*>(m.get())) {
      if (!same_form_padding(c->options)) continue;  // the strided ones stay float
      const torch::Tensor& w = c->weight;  // (out, C, k) -> (out, k C)
      c->int8.pack(w.permute({0, 2, 1}).reshape({w.size(0), -1}), c->bias);
    }
  }
}

torch::Tensor layer_norm(torch::nn::LayerNorm m, const torch::Tensor& x) {
  if (x.scalar_type() != torch::kBFloat16 || !m->weight.defined()) return m->forward(x);
  const auto& o = m->options;
  return torch::layer_norm(x.to(torch::kFloat), o.normalized_shape(), m->weight.to(torch::kFloat),
                           m->bias.to(torch::kFloat), o.eps())
      .to(torch::kBFloat16);
}

}  // namespace sh::nn
