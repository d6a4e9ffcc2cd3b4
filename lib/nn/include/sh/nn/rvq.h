// The part-wise RVQ-VAE as libtorch modules (includes torch/torch.h: use from .cpp files that
// need the modules; tools go through the torch-free tokenizer.h / train.h).
//
// Architecture as GestureLSM's RVQ-VAE (../shared/reference/generator-and-benchmark.md 1.5):
//   encoder  Conv1d(in, W, 3) ReLU, down_t x [Conv1d(W, W, 4, stride 2, pad 1), Resnet1D],
//            Conv1d(W, code_dim, 3)
//   decoder  Conv1d(code_dim, W, 3) ReLU, down_t x [Resnet1D, nearest x2, Conv1d(W, W, 3)],
//            Conv1d(W, W, 3) ReLU, Conv1d(W, in, 3)
//   Resnet1D depth blocks, dilations growth^(depth-1) .. 1; block: x + Drop(Conv1(ReLU(
//            Conv3_d(ReLU(x)))))
//   RVQ      num_quantizers stages, each a codebook (K x D, EMA-updated, dead codes reset to
//            batch vectors) seen through a learnable Linear(D, D) projection; codes chosen by
//            Gumbel-perturbed distances in training, nearest in eval; quantizer dropout.
// Differences from the reference, on purpose: one straight-through estimator for the summed
// quantisation (the reference adds one per stage, scaling the encoder's gradient by the
// number of active stages); a reset code restarts its EMA at the new vector (count 1).
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "sh/nn/layers.h"
#include "sh/nn/rvq_config.h"

namespace sh::nn {

struct ResBlockImpl : torch::nn::Module {
  ResBlockImpl(int width, int dilation, double dropout);
  torch::Tensor forward(const torch::Tensor& x);
  Conv1d conv1{nullptr}, conv2{nullptr};
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(ResBlock);

struct Resnet1DImpl : torch::nn::Module {
  Resnet1DImpl(int width, int depth, int growth, double dropout);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::ModuleList blocks;
};
TORCH_MODULE(Resnet1D);

struct EncoderImpl : torch::nn::Module {
  EncoderImpl(int in_dims, const RvqModelConfig& c);
  torch::Tensor forward(torch::Tensor x);  // (B, in, T) -> (B, code_dim, T / 2^down_t)
  torch::nn::Sequential net;
};
TORCH_MODULE(Encoder);

struct DecoderImpl : torch::nn::Module {
  DecoderImpl(int out_dims, const RvqModelConfig& c);
  torch::Tensor forward(torch::Tensor x);  // (B, code_dim, T') -> (B, out, T' * 2^down_t)
  torch::nn::Sequential net;
};
TORCH_MODULE(Decoder);

struct QuantizeResult {
  torch::Tensor quantized;   // (N, D), the projected codes (gradient reaches the projection)
  torch::Tensor codes;       // (N,) int64
  torch::Tensor loss;        // MSE(x, sg(q)) + MSE(sg(x), q)
  double perplexity = 0;     // of this batch's code histogram
  int64_t resets = 0;        // dead codes reset in this step (training only)
};

// One codebook stage. Buffers: codebook (K, D), code_sum (K, D), code_count (K), inited ().
struct QuantizerImpl : torch::nn::Module {
  QuantizerImpl(const RvqModelConfig& c);
  // x: (N, D) vectors. In training mode the codebook is initialised from the first batch and
  // EMA-updated; codes come from Gumbel-perturbed distances (tau > 0).
  QuantizeResult forward(const torch::Tensor& x);
  torch::Tensor projected_codebook();
  torch::Tensor nearest(const torch::Tensor& x);        // (N,) eval code choice
  torch::Tensor lookup(const torch::Tensor& codes);      // (N,) -> (N, D) projected codes
  RvqModelConfig config;
  torch::nn::Linear proj{nullptr};
  torch::Tensor codebook, code_sum, code_count, inited;

 private:
  // Decoding (eval mode, no gradient) asks for the projected codebook (and its squared norms)
  // twice per stage and call, a K x D x D product (1024 x 128 x 128 at the paper size: 1.2 GFLOP of a window's
  // three decodes); it is kept while the codebook and the projection are the same tensors at
  // the same version. The dataset loaders encode clips from several threads with one
  // tokenizer, so the cache is behind a mutex (unguarded, two threads could fill it at once).
  struct InferenceCodebook {
    torch::Tensor codes, norms;  // (K, D) projected codes, (K) their squared norms
  };
  InferenceCodebook inference_codebook();
  std::mutex cache_mutex_;
  InferenceCodebook cached_;
  std::vector<int64_t> cached_key_;
};
TORCH_MODULE(Quantizer);

struct RvqResult {
  torch::Tensor quantized;  // (B, D, T'), straight-through: the value of the codes, gradient of x
  torch::Tensor codes;      // (B, T', S) int64; stages skipped by quantizer dropout hold -1
  torch::Tensor commit;     // mean stage loss over active stages
  std::vector<double> perplexity;  // per active stage
  int64_t resets = 0;
  int active = 0;
};

struct ResidualVqImpl : torch::nn::Module {
  ResidualVqImpl(const RvqModelConfig& c);
  RvqResult forward(const torch::Tensor& x);  // x: (B, D, T')
  torch::Tensor quantize_codes(const torch::Tensor& x);  // eval: (B, D, T') -> (B, T', S)
  torch::Tensor decode_codes(const torch::Tensor& codes);  // (B, T', S) -> (B, D, T')
  RvqModelConfig config;
  torch::nn::ModuleList list;  // registered as "stages"
  std::vector<Quantizer> stages;
};
TORCH_MODULE(ResidualVq);

struct VaeResult {
  torch::Tensor recon;  // (B, T, C)
  torch::Tensor loss, recon_loss, commit;
  RvqResult rvq;
};

// One part's autoencoder. Inputs are normalised part frames (B, T, C), T a multiple of 4.
struct RvqVaeImpl : torch::nn::Module {
  RvqVaeImpl(int dims, const RvqModelConfig& c);
  VaeResult forward(const torch::Tensor& x);
  // The generator's latent: encoder output (pre-quantisation) / s_vq, (B, T / 4, code_dim).
  torch::Tensor encode_latent(const torch::Tensor& x);
  torch::Tensor encode_codes(const torch::Tensor& x);    // (B, T / 4, S)
  // latent * s_vq, re-quantised with every stage, decoded: (B, T, C).
  torch::Tensor decode_latent(const torch::Tensor& z);
  torch::Tensor decode_codes(const torch::Tensor& codes);
  int dims;
  RvqModelConfig config;
  Encoder encoder{nullptr};
  ResidualVq rvq{nullptr};
  Decoder decoder{nullptr};
};
TORCH_MODULE(RvqVae);

// A decoder run as a stream: latent tokens (quantised, (1, code_dim, n)) go in as they come,
// frames come out as soon as every token in their receptive field is in, and all the frames
// together equal one decoder forward on the whole sequence (in fp32 and bf16 to rounding of
// the same products; after quantize_int8 within int8 rounding, as activations are quantised
// per call and so per chunk). Each convolution keeps the tail of
// its input that its next outputs still read (zero padding before the first token and at
// finish(), as the whole decode pads); a residual block keeps the inputs its branch has not yet
// answered. Each token's work is done once: a window's decode costs its new tokens, not its
// tokens plus the receptive radius on both sides. Inference only (no autograd). The decoder
// must outlive the stream.
class DecoderStream {
 public:
  explicit DecoderStream(Decoder& decoder);
  DecoderStream(DecoderStream&&) noexcept;
  ~DecoderStream();
  torch::Tensor push(const torch::Tensor& tokens);  // (1, code_dim, n) -> (1, out, m), m >= 0
  // The frames still held back (none if nothing was pushed); the stream then ends: another
  // push or finish is std::logic_error.
  torch::Tensor finish();
  struct Stage;

 private:
  std::vector<std::unique_ptr<Stage>> stages_;
  int64_t out_channels_ = 0;
  bool pushed_ = false, finished_ = false;
};

// Parameters and buffers by dotted name, as PyTorch's state_dict() names them.
std::vector<std::pair<std::string, torch::Tensor>> state_tensors(const torch::nn::Module& m);

}  // namespace sh::nn

#include "sh/motion/parts.h"

namespace sh::nn {
// The model of one part (input width part_dims(part)).
inline RvqVae make_part_model(motion::Part part, const RvqModelConfig& c) {
  return RvqVae(motion::part_dims(part), c);
}
}  // namespace sh::nn
