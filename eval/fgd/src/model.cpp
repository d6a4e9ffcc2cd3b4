#include "model.h"

#include <cmath>

namespace sh::fgd {

SkeletonConvImpl::SkeletonConvImpl(const std::vector<std::vector<int>>& neighbours, int in_per_edge, int out_per_edge,
                                   int kernel, int stride_, int padding_)
    : stride(stride_), padding(padding_) {
  const int edges = static_cast<int>(neighbours.size());
  torch::Tensor m = torch::zeros({edges * out_per_edge, edges * in_per_edge, kernel});
  for (int e = 0; e < edges; ++e) {
    for (int n : neighbours[e]) {
      m.slice(0, e * out_per_edge, (e + 1) * out_per_edge).slice(1, n * in_per_edge, (n + 1) * in_per_edge).fill_(1.0);
    }
  }
  mask = register_buffer("mask", m);
  // Kaiming-uniform over each output's real fan-in (its neighbours' channels), as a dense conv
  // of that fan-in would start.
  torch::Tensor w = torch::empty({edges * out_per_edge, edges * in_per_edge, kernel});
  torch::Tensor b = torch::empty({edges * out_per_edge});
  for (int e = 0; e < edges; ++e) {
    const double fan_in = static_cast<double>(neighbours[e].size() * in_per_edge * kernel);
    const double bound = 1.0 / std::sqrt(fan_in);
    w.slice(0, e * out_per_edge, (e + 1) * out_per_edge).uniform_(-bound, bound);
    b.slice(0, e * out_per_edge, (e + 1) * out_per_edge).uniform_(-bound, bound);
  }
  weight = register_parameter("weight", w * m);
  bias = register_parameter("bias", b);
}

torch::Tensor SkeletonConvImpl::forward(const torch::Tensor& x) {
  return torch::conv1d(x, weight * mask, bias, stride, padding);
}

SkeletonPoolImpl::SkeletonPoolImpl(const Pooling& pooling, int in_edges, int per_edge_) : per_edge(per_edge_) {
  torch::Tensor m = torch::zeros({static_cast<int64_t>(pooling.groups.size()), in_edges});
  for (size_t g = 0; g < pooling.groups.size(); ++g) {
    for (int e : pooling.groups[g]) m[static_cast<int64_t>(g)][e] = 1.0 / static_cast<double>(pooling.groups[g].size());
  }
  matrix = register_buffer("matrix", m);
}

torch::Tensor SkeletonPoolImpl::forward(const torch::Tensor& x) {
  const int64_t b = x.size(0), t = x.size(2), e_in = matrix.size(1), e_out = matrix.size(0);
  const torch::Tensor v = x.view({b, e_in, per_edge, t});
  return torch::einsum("oe,bect->boct", {matrix, v}).reshape({b, e_out * per_edge, t});
}

SkeletonResidualImpl::SkeletonResidualImpl(const Skeleton& skeleton, int in_per_edge, int out_per_edge) {
  const auto neighbours = edge_neighbours(skeleton, 2);
  const int edges = skeleton.num_edges();
  residual = register_module("residual", SkeletonConv(neighbours, in_per_edge, out_per_edge, 4, 2, 1));
  shortcut = register_module("shortcut", SkeletonConv(neighbours, in_per_edge, out_per_edge, 1, 2, 0));
  norm = register_module("norm", torch::nn::GroupNorm(10, edges * out_per_edge));
  const Pooling p = pool_skeleton(skeleton);
  pool = register_module("pool", SkeletonPool(p, edges, out_per_edge));
  pooled = p.pooled;
}

torch::Tensor SkeletonResidualImpl::forward(const torch::Tensor& x) {
  return torch::tanh(pool->forward(norm->forward(residual->forward(x)) + shortcut->forward(x)));
}

MotionEncoderImpl::MotionEncoderImpl() {
  Skeleton s = smplx_skeleton();
  int per_edge = 6;
  for (int out_per_edge : {6, 6, 12, 12}) {
    SkeletonResidual layer(s, per_edge, out_per_edge);
    s = layer->pooled;
    per_edge = out_per_edge;
    layers->push_back(layer);
  }
  register_module("layers", layers);
}

torch::Tensor MotionEncoderImpl::forward(torch::Tensor x) {
  for (const auto& layer : *layers) x = layer->as<SkeletonResidualImpl>()->forward(x);
  return x;
}

MotionDecoderImpl::MotionDecoderImpl(int width) {
  namespace nn = torch::nn;
  net->push_back(nn::Conv1d(nn::Conv1dOptions(kFeatureChannels, width, 3).padding(1)));
  net->push_back(nn::ReLU());
  for (int i = 0; i < 4; ++i) {
    net->push_back(nn::Upsample(nn::UpsampleOptions().scale_factor(std::vector<double>{2.0}).mode(torch::kNearest)));
    net->push_back(nn::Conv1d(nn::Conv1dOptions(width, width, 3).padding(1)));
    net->push_back(nn::ReLU());
  }
  net->push_back(nn::Conv1d(nn::Conv1dOptions(width, kInputChannels, 3).padding(1)));
  register_module("net", net);
}

torch::Tensor MotionDecoderImpl::forward(const torch::Tensor& z) { return net->forward(z); }

MotionAutoencoderImpl::MotionAutoencoderImpl() {
  encoder = register_module("encoder", MotionEncoder());
  decoder = register_module("decoder", MotionDecoder());
}

void init_from_data(MotionAutoencoderImpl& model, const torch::Tensor& mean, const torch::Tensor& std,
                    double min_std) {
  torch::NoGradGuard no_grad;
  const torch::Tensor mu = mean.to(torch::kFloat32).reshape({kInputChannels});
  const torch::Tensor sd = std.to(torch::kFloat32).reshape({kInputChannels}).clamp_min(min_std);
  // Encoder, first layer: W x + b with x = mu + sd z becomes W' z + b' for W' = W sd, so take
  // W = W0 / sd and b = b0 - W mu, summed over the kernel taps (zero padding at the clip ends
  // leaves a small edge effect, as in any conv).
  auto& first = *model.encoder->layers[0]->as<SkeletonResidualImpl>();
  for (SkeletonConvImpl* conv : {first.residual.get(), first.shortcut.get()}) {
    conv->weight.div_(sd.view({1, kInputChannels, 1}));
    conv->weight.mul_(conv->mask);
    conv->bias.sub_((conv->weight * mu.view({1, kInputChannels, 1})).sum({1, 2}));
  }
  // Decoder, last layer: outputs mu + sd * (W0 h + b0).
  auto* last = model.decoder->net->ptr(model.decoder->net->size() - 1)->as<torch::nn::Conv1dImpl>();
  last->weight.mul_(sd.view({kInputChannels, 1, 1}));
  last->bias.mul_(sd).add_(mu);
}

torch::Tensor sixd_to_matrix(const torch::Tensor& d6) {
  const torch::Tensor a1 = d6.narrow(-1, 0, 3), a2 = d6.narrow(-1, 3, 3);
  const torch::Tensor b1 = torch::nn::functional::normalize(a1, torch::nn::functional::NormalizeFuncOptions().dim(-1));
  const torch::Tensor b2 = torch::nn::functional::normalize(a2 - (b1 * a2).sum(-1, true) * b1,
                                                           torch::nn::functional::NormalizeFuncOptions().dim(-1));
  const torch::Tensor b3 = torch::cross(b1, b2, -1);
  return torch::stack({b1, b2, b3}, -2);
}

torch::Tensor reconstruction_loss(const torch::Tensor& pred, const torch::Tensor& target, torch::Tensor* geodesic,
                                  const LossWeights& w) {
  // (B, 330, T) -> (B, T, 55, 3, 3)
  auto to_rot = [](const torch::Tensor& x) {
    return sixd_to_matrix(x.transpose(1, 2).reshape({x.size(0), x.size(2), 55, 6}));
  };
  const torch::Tensor rp = to_rot(pred), rt = to_rot(target);
  // Geodesic angle of R_p^T R_t: trace = sum of the elementwise product. The clamp keeps acos'
  // gradient finite at 0 and pi.
  const torch::Tensor cos = (((rp * rt).sum({-1, -2}) - 1.0) / 2.0).clamp(-1.0 + 1e-6, 1.0 - 1e-6);
  const torch::Tensor angle = torch::acos(cos).mean();
  if (geodesic) *geodesic = angle.detach();
  const torch::Tensor vp = rp.narrow(1, 1, rp.size(1) - 1) - rp.narrow(1, 0, rp.size(1) - 1);
  const torch::Tensor vt = rt.narrow(1, 1, rt.size(1) - 1) - rt.narrow(1, 0, rt.size(1) - 1);
  const torch::Tensor ap = vp.narrow(1, 1, vp.size(1) - 1) - vp.narrow(1, 0, vp.size(1) - 1);
  const torch::Tensor at = vt.narrow(1, 1, vt.size(1) - 1) - vt.narrow(1, 0, vt.size(1) - 1);
  return w.geodesic * angle + w.velocity * torch::l1_loss(vp, vt) + w.acceleration * torch::l1_loss(ap, at);
}

}  // namespace sh::fgd
