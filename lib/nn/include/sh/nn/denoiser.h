// The speech-to-motion denoiser as libtorch modules (includes torch/torch.h: use from .cpp files
// that need the modules).
//
// Architecture as the paper's III-A (../shared/reference/paper-socialhumanoid.tex):
//   tokens   per-part Linear(latent_dim -> d) of each RVQ latent token (B, P, T, D)
//   emb      seed embedding (h tokens x P x D flattened, Linear -> d) + embedding of t and of
//            t - r (sinusoids; the t - r one through a zero-initialised Linear, then an MLP) +
//            embedding of the guidance tuple (1 - 1/omega, t_min, t_max) (sinusoids, MLP)
//   fuse     cat(token, emb) -> Linear(2d -> d) on every token, then temporal RoPE per part
//   cross    cross_layers pre-norm blocks on the concatenated part channels (B, T, P*d): queries
//            the motion, keys/values the condition sequence; with cross_rope, RoPE on queries
//            and keys over the shared time axis, so a token finds its own audio frame (the
//            condition has no other position signal); with cond_norm, a LayerNorm on the
//            condition (both off in the paper profile, as Eq. 4)
//   cond     audio (B, T*4, channels) -> conv encoder -> avg-pool to the token rate (B, T, P*d),
//            + emotion and speaker embeddings per token (index -1 -> a learned "unknown" row,
//            trained by label dropout);
//            a learned null sequence (T, P*d) replaces it where keep is false (CFG, dropout)
//   st       st_layers blocks on (B, P, T, d): x += DP(temporal attention over T per part, RoPE);
//            x += DP(spatial attention over P per token, part-axis RoPE); x += DP(MLP); pre-norm
//   heads    final LayerNorm, per-part Linear(d -> D) heads u and v
// Attention is written from matmul and softmax so libtorch's forward-mode AD (the exact JVP of
// flow.h) goes through every op; over the 3 parts it is broadcast products and sums, as 3 x 3
// batched matmuls are slow in 1.13 (376 us fp32 for the (384, 3, 64) batch, bench_gen --profile).
// The ablations (temporal_attention, spatial_attention, affect_condition = emotion,
// speaker_condition) leave the corresponding sub-modules out.
#pragma once

#include <torch/torch.h>

#include "sh/nn/denoiser_config.h"
#include "sh/nn/layers.h"

namespace sh::nn {

struct Condition {
  torch::Tensor audio;    // (B, tokens * frames_per_token, DenoiserConfig::audio_row()) float
  torch::Tensor emotion;  // (B) int64, -1 = unknown (undefined = all unknown)
  torch::Tensor speaker;  // (B) int64, -1 = unknown (undefined = all unknown)
  torch::Tensor keep;     // (B) bool or float; false -> the null condition (undefined = keep all)
};

struct DenoiserOutput {
  torch::Tensor u, v;  // each (B, parts, tokens, latent_dim)
};

// Sinusoidal embedding of scalars in [0, 1] (not scaled by 1000): (B) -> (B, dim), [cos | sin],
// frequencies exp(-ln(1e4) k / (dim/2)).
torch::Tensor timestep_embedding(const torch::Tensor& t, int dim);

// Rotary position embedding over one axis, rotate-half form: x * cos + swap_halves(x) * sin
// with the sign of the rotation folded into the sin table ([-sin | sin]), tables (n, head_dim).
struct Rope {
  Rope() = default;
  Rope(int n, int head_dim);
  // x (..., n, head_dim) -> rotated. The tables are cast to x's dtype/device once and kept.
  torch::Tensor apply(const torch::Tensor& x) const;
  torch::Tensor cos, sin;
  mutable torch::Tensor cos_cast, sin_cast;  // the last cast (bfloat16 generation)
};

// Multi-head attention from matmul/softmax. q_in (N, Lq, dim), kv_in (N, Lk, dim).
// Self-attention projects q, k, v with one fused Linear (dim -> 3 dim); cross-attention has q
// (dim -> dim) and kv (dim -> 2 dim).
struct AttentionImpl : torch::nn::Module {
  AttentionImpl(int dim, int heads, double dropout, bool cross);
  // kv_in is used (and required) by cross-attention only. RoPE (head_dim tables) on q and k.
  torch::Tensor forward(const torch::Tensor& q_in, const torch::Tensor& kv_in, const Rope* rope_q,
                        const Rope* rope_k);
  int dim, heads;
  double dropout;
  bool cross;
  Linear qkv{nullptr}, q{nullptr}, kv{nullptr}, out{nullptr};
};
TORCH_MODULE(Attention);

struct MlpImpl : torch::nn::Module {
  MlpImpl(int dim, int hidden, double dropout);
  torch::Tensor forward(const torch::Tensor& x);
  Linear fc1{nullptr}, fc2{nullptr};
  double dropout;
};
TORCH_MODULE(Mlp);

// Stochastic depth: in training, zero the branch of a whole sample with probability p and scale
// the rest by 1 / (1 - p); the identity in eval.
torch::Tensor drop_path(const torch::Tensor& x, double p, bool training);

struct CrossBlockImpl : torch::nn::Module {
  // rope: RoPE on queries and keys; cond_norm: a LayerNorm on the condition (cross_rope and
  // cond_norm of the config; the paper has neither).
  CrossBlockImpl(int dim, int heads, int hidden, double dropout, double drop_path, bool rope, bool cond_norm);
  // x (B, T, dim), cond (B, T, dim)
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& cond, const Rope& rope_qk);
  bool rope;
  torch::nn::LayerNorm norm1{nullptr}, norm_c{nullptr}, norm2{nullptr};
  Attention attn{nullptr};
  Mlp mlp{nullptr};
  double drop_path_rate;
};
TORCH_MODULE(CrossBlock);

struct SpatialTemporalBlockImpl : torch::nn::Module {
  SpatialTemporalBlockImpl(const DenoiserConfig& c, double drop_path);
  // x (B, P, T, d)
  torch::Tensor forward(const torch::Tensor& x, const Rope& rope_time, const Rope& rope_part);
  bool temporal, spatial;
  torch::nn::LayerNorm norm_t{nullptr}, norm_s{nullptr}, norm_m{nullptr};
  Attention attn_t{nullptr}, attn_s{nullptr};
  Mlp mlp{nullptr};
  double drop_path_rate;
};
TORCH_MODULE(SpatialTemporalBlock);

// Audio features per motion frame -> (B, T, cond_dim) at the token rate.
struct AudioEncoderImpl : torch::nn::Module {
  AudioEncoderImpl(const DenoiserConfig& c);
  torch::Tensor forward(const torch::Tensor& audio);  // (B, T*4, C) -> (B, T, cond_dim)
  Conv1d conv_in{nullptr}, conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr},
      conv_out{nullptr};
  int frames_per_token;
};
TORCH_MODULE(AudioEncoder);

// The paper's audio path (audio_input "wav", GestureLSM's WavEncoder form): the 16 kHz
// amplitude and onset channels of sample_features, kSamplesPerFrame = 512 per motion frame, as
// one (B, 2, T*4*512) signal; six blocks of a kernel-15 convolution (strides 4, 4, 4, 2, 2, 2:
// one output per motion frame) and LeakyReLU(0.2), widths audio_width x (1/8, 1/4, 1/2, 1/2, 1,
// 1), He-initialised; a 1x1 convolution to cond_dim; avg-pool to the token rate. GestureLSM's blocks also carry
// BatchNorm and a second convolution; both are left out for the CPU budget (the stack is about
// 180 M multiply-adds per 128-frame window at audio_width 128, counted from the layer shapes).
struct WavEncoderImpl : torch::nn::Module {
  WavEncoderImpl(const DenoiserConfig& c);
  torch::Tensor forward(const torch::Tensor& audio);  // (B, T*4, 2*512) -> (B, T, cond_dim)
  torch::nn::ModuleList blocks{nullptr};
  Conv1d conv_out{nullptr};
  int frames_per_token, channels;
};
TORCH_MODULE(WavEncoder);

struct DenoiserImpl : torch::nn::Module {
  explicit DenoiserImpl(const DenoiserConfig& c);

  // z (B, P, T, D) noisy latents; t, r (B) times with r <= t; guidance (B, 3) = (omega, t_min,
  // t_max) (omega >= 1; a net trained without guidance should get (1, 0, 1)); seed (B, h, P, D)
  // clean history tokens; c the condition. Shapes are checked (std::invalid_argument).
  DenoiserOutput forward(const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                         const torch::Tensor& guidance, const torch::Tensor& seed, const Condition& c);
  // The condition sequence (B, T, cond_dim): audio encoder + emotion/speaker embeddings, the
  // null sequence where keep is false. Depends only on c, so a sampler computes it once per
  // window and passes it to forward_encoded for every step (and a JVP keeps it fixed).
  torch::Tensor encode_condition(const Condition& c);
  // forward with a precomputed encode_condition(c).
  DenoiserOutput forward_encoded(const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                                 const torch::Tensor& guidance, const torch::Tensor& seed,
                                 const torch::Tensor& cond_seq);
  // The null condition sequence for a batch of b (B, T, cond_dim).
  torch::Tensor null_condition(int64_t b);

  DenoiserConfig config;
  torch::Tensor in_w, in_b;           // (P, D, d), (P, d)  per-part token projection
  torch::Tensor u_w, u_b, v_w, v_b;   // (P, d, D), (P, D)  per-part output heads
  Linear seed_proj{nullptr}, time_h{nullptr}, time_fc1{nullptr}, time_fc2{nullptr},
      guide_fc1{nullptr}, guide_fc2{nullptr}, fuse{nullptr};
  AudioEncoder audio{nullptr};    // audio_input "frames"
  WavEncoder wav_audio{nullptr};  // audio_input "wav"
  torch::nn::Embedding emotion{nullptr}, speaker{nullptr};  // num + 1 rows: the last is "unknown"
  torch::Tensor null_cond;            // (T, cond_dim)
  torch::nn::ModuleList cross, st;
  torch::nn::LayerNorm norm_out{nullptr};
  Rope rope_tokens, rope_cross, rope_time, rope_part;
};
TORCH_MODULE(Denoiser);

// Number of scalar parameters (not buffers).
int64_t count_parameters(const torch::nn::Module& m);

}  // namespace sh::nn
