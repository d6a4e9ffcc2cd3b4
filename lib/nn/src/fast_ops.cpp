#include "fast_ops.h"

namespace sh::nn {

torch::Tensor linear(torch::nn::Linear m, const torch::Tensor& x) {
  if (x.dim() <= 2 || !m->bias.defined()) return m->forward(x);
  auto sizes = x.sizes().vec();
  sizes.back() = m->weight.size(0);
  return torch::addmm(m->bias, x.reshape({-1, x.size(-1)}), m->weight.t()).view(sizes);
}

torch::Tensor layer_norm(torch::nn::LayerNorm m, const torch::Tensor& x) {
  if (x.scalar_type() != torch::kBFloat16 || !m->weight.defined()) return m->forward(x);
  const auto& o = m->options;
  return torch::layer_norm(x.to(torch::kFloat), o.normalized_shape(), m->weight.to(torch::kFloat),
                           m->bias.to(torch::kFloat), o.eps())
      .to(torch::kBFloat16);
}

torch::Tensor conv1d(torch::nn::Conv1d m, const torch::Tensor& x) {
  const auto& o = m->options;
  const auto* padding = c10::get_if<torch::ExpandingArray<1>>(&o.padding());
  const bool inference = !torch::GradMode::is_enabled() && !x._fw_grad(0).defined();
  const auto dtype = x.scalar_type();
  if (!inference || !padding || !x.device().is_cpu() || !at::hasMKLDNN() ||
      !c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode()) ||
      (dtype != torch::kFloat && dtype != torch::kBFloat16))
    return m->forward(x);
  c10::optional<torch::Tensor> bias;
  if (m->bias.defined()) bias = m->bias;
  return at::mkldnn_convolution(x.contiguous(), m->weight, bias, *padding, *o.stride(), *o.dilation(), o.groups());
}

}  // namespace sh::nn
