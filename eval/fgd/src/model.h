// The FGD motion autoencoder as libtorch modules (internal; includes torch/torch.h).
//
// Encoder = BEAT2's LocalEncoder (generator-and-benchmark.md 3.1): 4 skeleton-residual layers
// over the 55 edges (6 channels per edge = one 6D rotation), channels per edge 6, 6, 12, 12;
// each layer: residual = masked SkeletonConv(k 4, stride 2, zero pad 1, radius 2) -> GroupNorm(10),
// shortcut = masked SkeletonConv(k 1, stride 2), sum -> SkeletonPool -> tanh. Edges 55 -> 35 ->
// 20 -> 20 -> 20, so the output is 240 channels per 16 frames.
// Decoder (training only): conv and nearest x2 upsampling, four times, back to 330 channels.
#pragma once

#include <vector>

#include <torch/torch.h>

#include "sh/fgd/skeleton.h"

namespace sh::fgd {

inline constexpr int kInputChannels = 330;   // 55 joints x 6D
inline constexpr int kFeatureChannels = 240;  // 20 edges x 12
inline constexpr int kDownsample = 16;

struct SkeletonConvImpl : torch::nn::Module {
  SkeletonConvImpl(const std::vector<std::vector<int>>& neighbours, int in_per_edge, int out_per_edge, int kernel,
                   int stride, int padding);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias, mask;
  int stride, padding;
};
TORCH_MODULE(SkeletonConv);

struct SkeletonPoolImpl : torch::nn::Module {
  SkeletonPoolImpl(const Pooling& pooling, int in_edges, int per_edge);
  torch::Tensor forward(const torch::Tensor& x);  // (B, E_in * C, T) -> (B, E_out * C, T)
  torch::Tensor matrix;  // E_out x E_in, rows average their group
  int per_edge;
};
TORCH_MODULE(SkeletonPool);

struct SkeletonResidualImpl : torch::nn::Module {
  SkeletonResidualImpl(const Skeleton& skeleton, int in_per_edge, int out_per_edge);
  torch::Tensor forward(const torch::Tensor& x);
  SkeletonConv residual{nullptr}, shortcut{nullptr};
  torch::nn::GroupNorm norm{nullptr};
  SkeletonPool pool{nullptr};
  Skeleton pooled;
};
TORCH_MODULE(SkeletonResidual);

struct MotionEncoderImpl : torch::nn::Module {
  MotionEncoderImpl();
  torch::Tensor forward(torch::Tensor x);  // (B, 330, T) -> (B, 240, T / 16)
  torch::nn::ModuleList layers;
};
TORCH_MODULE(MotionEncoder);

struct MotionDecoderImpl : torch::nn::Module {
  explicit MotionDecoderImpl(int width = 128);
  torch::Tensor forward(const torch::Tensor& z);  // (B, 240, T / 16) -> (B, 330, T)
  torch::nn::Sequential net;
};
TORCH_MODULE(MotionDecoder);

struct MotionAutoencoderImpl : torch::nn::Module {
  MotionAutoencoderImpl();
  MotionEncoder encoder{nullptr};
  MotionDecoder decoder{nullptr};
};
TORCH_MODULE(MotionAutoencoder);

// Folds the training data's per-channel statistics of the 330 input channels into the first
// encoder layer and the last decoder layer, as if the network were fed z-scored 6D and
// predicted z-scored 6D, while its input and output stay raw 6D (the reference's contract, so
// weights exported from PyTorch still load). Why: the 6D of a joint moves by a few hundredths
// around a large constant (a rotation's rows are unit vectors), and with default weights the
// motion is a tiny ripple on that constant; Adam moves a weight by about lr per step, so
// learning the x20..x100 gain the motion needs takes thousands of steps, and until then the
// features are the static pose. std is floored at `min_std` so still channels (the eyes) are
// not amplified without bound.
void init_from_data(MotionAutoencoderImpl& model, const torch::Tensor& mean, const torch::Tensor& std,
                    double min_std);

// (..., 6) rows-6D -> (..., 3, 3) rotation matrices (Gram-Schmidt on the rows, as lib/motion).
torch::Tensor sixd_to_matrix(const torch::Tensor& d6);
// The training loss of the reference AE: 10 x mean geodesic angle + L1 of the rotation
// matrices' velocity + L1 of their acceleration (the default weights). pred, target: (B, 330, T).
struct LossWeights {
  double geodesic = 10.0, velocity = 1.0, acceleration = 1.0;
};
torch::Tensor reconstruction_loss(const torch::Tensor& pred, const torch::Tensor& target, torch::Tensor* geodesic,
                                  const LossWeights& weights = {});

}  // namespace sh::fgd
