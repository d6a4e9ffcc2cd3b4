#include "sh/nn/denoiser.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sh::nn {
namespace {
namespace F = torch::nn::functional;

std::string shape_of(const torch::Tensor& t) {
  if (!t.defined()) return "undefined";
  std::string s = "(";
  for (int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
  return s + ")";
}

void check_shape(const torch::Tensor& t, std::vector<int64_t> want, const char* name) {
  bool ok = t.defined() && t.dim() == static_cast<int64_t>(want.size());
  for (size_t i = 0; ok && i < want.size(); ++i) ok = want[i] < 0 || t.size(static_cast<int64_t>(i)) == want[i];
  if (!ok) {
    std::string w = "(";
    for (size_t i = 0; i < want.size(); ++i) w += (i ? ", " : "") + (want[i] < 0 ? std::string("B") : std::to_string(want[i]));
    throw std::invalid_argument(std::string("denoiser: ") + name + " has shape " + shape_of(t) + ", expected " + w + ")");
  }
}

// A per-part linear map: x (B, P, T, in) @ w (P, in, out) + b (P, out).
torch::Tensor part_linear(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  return torch::matmul(x, w) + b.unsqueeze(1);
}

// Labels with -1 (unknown) mapped to the last embedding row.
torch::Tensor label_index(const torch::Tensor& labels, int64_t b, int unknown, const torch::Device& device) {
  if (!labels.defined()) return torch::full({b}, unknown, torch::dtype(torch::kLong).device(device));
  if (labels.dim() != 1 || labels.size(0) != b)
    throw std::invalid_argument("denoiser: a label tensor has shape " + shape_of(labels) + ", expected (" +
                                std::to_string(b) + ")");
  auto l = labels.to(device, torch::kLong);
  if ((l >= unknown).any().item<bool>() || (l < -1).any().item<bool>())
    throw std::invalid_argument("denoiser: label out of range (-1 .. " + std::to_string(unknown - 1) + ")");
  return torch::where(l < 0, torch::full_like(l, unknown), l);
}

}  // namespace

torch::Tensor timestep_embedding(const torch::Tensor& t, int dim) {
  const int half = dim / 2;
  auto freqs = torch::exp(torch::arange(half, t.options()) * (-std::log(10000.0) / half));
  auto args = t.reshape({-1, 1}) * freqs.unsqueeze(0);
  auto emb = torch::cat({torch::cos(args), torch::sin(args)}, -1);
  if (dim % 2) emb = torch::cat({emb, torch::zeros({emb.size(0), 1}, emb.options())}, -1);
  return emb;
}

Rope::Rope(int n, int head_dim) {
  auto inv = torch::pow(10000.0, -torch::arange(0, head_dim, 2, torch::kFloat) / head_dim);  // (hd/2)
  auto ang = torch::outer(torch::arange(n, torch::kFloat), inv);                               // (n, hd/2)
  cos = torch::cos(torch::cat({ang, ang}, -1));
  sin = torch::cat({-torch::sin(ang), torch::sin(ang)}, -1);
}

torch::Tensor Rope::apply(const torch::Tensor& x) const {
  const torch::Tensor* c = &cos;
  const torch::Tensor* s = &sin;
  if (cos.scalar_type() != x.scalar_type() || cos.device() != x.device()) {
    if (!cos_cast.defined() || cos_cast.scalar_type() != x.scalar_type() || cos_cast.device() != x.device()) {
      // Outside any inference mode, so the kept tables can also meet ordinary tensors later.
      c10::InferenceMode off(false);
      torch::NoGradGuard no_grad;
      cos_cast = cos.to(x.device(), x.scalar_type());
      sin_cast = sin.to(x.device(), x.scalar_type());
    }
    c = &cos_cast;
    s = &sin_cast;
  }
  const int64_t half = x.size(-1) / 2;
  auto swapped = torch::cat({x.narrow(-1, half, half), x.narrow(-1, 0, half)}, -1);
  return torch::addcmul(x * *c, swapped, *s);
}

AttentionImpl::AttentionImpl(int dim_, int heads_, double dropout_, bool cross_)
    : dim(dim_), heads(heads_), dropout(dropout_), cross(cross_) {
  if (cross) {
    q = register_module("q", Linear(dim, dim));
    kv = register_module("kv", Linear(dim, 2 * dim));
  } else {
    qkv = register_module("qkv", Linear(dim, 3 * dim));
  }
  out = register_module("out", Linear(dim, dim));
}

torch::Tensor AttentionImpl::forward(const torch::Tensor& q_in, const torch::Tensor& kv_in, const Rope* rope_q,
                                     const Rope* rope_k) {
  const int64_t n = q_in.size(0), lq = q_in.size(1), hd = dim / heads;
  torch::Tensor qh, kh, vh;  // (N, H, L, hd)
  if (cross) {
    const int64_t lk = kv_in.size(1);
    qh = q(q_in).view({n, lq, heads, hd}).transpose(1, 2);
    auto kvh = kv(kv_in).view({n, lk, 2, heads, hd}).permute({2, 0, 3, 1, 4});
    kh = kvh[0];
    vh = kvh[1];
  } else {
    auto all = qkv(q_in).view({n, lq, 3, heads, hd}).permute({2, 0, 3, 1, 4});
    qh = all[0];
    kh = all[1];
    vh = all[2];
  }
  if (rope_q) qh = rope_q->apply(qh);
  if (rope_k) kh = rope_k->apply(kh);
  const int64_t lk = kh.size(2);
  const double scale = 1.0 / std::sqrt(static_cast<double>(hd));
  if (lq * lk <= 16) {
    // A few keys (the parts): scores and the weighted sum as broadcast products and sums.
    auto att = torch::softmax((qh.unsqueeze(-2) * kh.unsqueeze(-3)).sum(-1) * scale, -1);  // (N, H, Lq, Lk)
    if (dropout > 0 && is_training()) att = F::dropout(att, F::DropoutFuncOptions().p(dropout).training(true));
    auto o = (att.unsqueeze(-1) * vh.unsqueeze(-3)).sum(-2);  // (N, H, Lq, hd)
    return out(o.transpose(1, 2).reshape({n, lq, dim}));
  }
  // 3-D bmm over (N * H) rather than 4-D matmul (measured 5-10x slower in a microbenchmark,
  // ../shared/reference/stack-feasibility.md).
  auto q3 = qh.reshape({n * heads, lq, hd}), k3 = kh.reshape({n * heads, lk, hd}), v3 = vh.reshape({n * heads, lk, hd});
  auto att = torch::bmm(q3, k3.transpose(1, 2)) * scale;
  att = torch::softmax(att, -1);
  if (dropout > 0 && is_training()) att = F::dropout(att, F::DropoutFuncOptions().p(dropout).training(true));
  auto o = torch::bmm(att, v3).view({n, heads, lq, hd}).transpose(1, 2).reshape({n, lq, dim});
  return out(o);
}

MlpImpl::MlpImpl(int dim, int hidden, double dropout_) : dropout(dropout_) {
  fc1 = register_module("fc1", Linear(dim, hidden));
  fc2 = register_module("fc2", Linear(hidden, dim));
}

torch::Tensor MlpImpl::forward(const torch::Tensor& x) {
  auto h = torch::gelu(fc1(x));
  if (dropout > 0 && is_training()) h = F::dropout(h, F::DropoutFuncOptions().p(dropout).training(true));
  return fc2(h);
}

torch::Tensor drop_path(const torch::Tensor& x, double p, bool training) {
  if (!training || p <= 0) return x;
  std::vector<int64_t> shape(static_cast<size_t>(x.dim()), 1);
  shape[0] = x.size(0);
  auto keep = torch::bernoulli(torch::full(shape, 1.0 - p, x.options().requires_grad(false))) / (1.0 - p);
  return x * keep;
}

CrossBlockImpl::CrossBlockImpl(int dim, int heads, int hidden, double dropout, double dp, bool rope, bool cond_norm)
    : rope(rope), drop_path_rate(dp) {
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  if (cond_norm) norm_c = register_module("norm_c", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  attn = register_module("attn", Attention(dim, heads, dropout, true));
  mlp = register_module("mlp", Mlp(dim, hidden, dropout));
}

torch::Tensor CrossBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& cond, const Rope& rope_qk) {
  const Rope* r = rope ? &rope_qk : nullptr;
  auto c = norm_c ? layer_norm(norm_c, cond) : cond;
  auto h = x + drop_path(attn(layer_norm(norm1, x), c, r, r), drop_path_rate, is_training());
  return h + drop_path(mlp(layer_norm(norm2, h)), drop_path_rate, is_training());
}

SpatialTemporalBlockImpl::SpatialTemporalBlockImpl(const DenoiserConfig& c, double dp)
    : temporal(c.temporal_attention), spatial(c.spatial_attention), drop_path_rate(dp) {
  const auto ln = [&] { return torch::nn::LayerNorm(torch::nn::LayerNormOptions({c.d_model})); };
  if (temporal) {
    norm_t = register_module("norm_t", ln());
    attn_t = register_module("attn_t", Attention(c.d_model, c.heads, c.dropout, false));
  }
  if (spatial) {
    norm_s = register_module("norm_s", ln());
    attn_s = register_module("attn_s", Attention(c.d_model, c.heads, c.dropout, false));
  }
  norm_m = register_module("norm_m", ln());
  mlp = register_module("mlp", Mlp(c.d_model, c.ff, c.dropout));
}

torch::Tensor SpatialTemporalBlockImpl::forward(const torch::Tensor& x_in, const Rope& rope_time,
                                                const Rope& rope_part) {
  const int64_t b = x_in.size(0), p = x_in.size(1), t = x_in.size(2), d = x_in.size(3);
  auto x = x_in;
  if (temporal) {
    auto h = layer_norm(norm_t, x).reshape({b * p, t, d});
    auto a = attn_t->forward(h, torch::Tensor(), &rope_time, &rope_time).view({b, p, t, d});
    x = x + drop_path(a, drop_path_rate, is_training());
  }
  if (spatial) {
    auto h = layer_norm(norm_s, x).transpose(1, 2).reshape({b * t, p, d});
    auto a = attn_s->forward(h, torch::Tensor(), &rope_part, &rope_part).view({b, t, p, d}).transpose(1, 2);
    x = x + drop_path(a, drop_path_rate, is_training());
  }
  return x + drop_path(mlp(layer_norm(norm_m, x)), drop_path_rate, is_training());
}

AudioEncoderImpl::AudioEncoderImpl(const DenoiserConfig& c) : frames_per_token(c.frames_per_token) {
  const int w = c.audio_width;
  const auto conv = [&](int in, int out, int k, int dil) {
    return Conv1d(torch::nn::Conv1dOptions(in, out, k).padding(dil * (k - 1) / 2).dilation(dil));
  };
  // Receptive field 1 + 6 + 4 (1 + 2 + 4 + 8) = 67 motion frames (about 2.2 s at 30 fps).
  conv_in = register_module("conv_in", conv(c.audio_channels, w, 7, 1));
  conv1 = register_module("conv1", conv(w, w, 5, 1));
  conv2 = register_module("conv2", conv(w, w, 5, 2));
  conv3 = register_module("conv3", conv(w, w, 5, 4));
  conv4 = register_module("conv4", conv(w, w, 5, 8));
  conv_out = register_module("conv_out", conv(w, c.cond_dim(), 1, 1));
}

torch::Tensor AudioEncoderImpl::forward(const torch::Tensor& audio) {
  auto x = torch::gelu(conv_in(audio.transpose(1, 2)));
  x = x + conv2(torch::gelu(conv1(x)));
  x = x + conv4(torch::gelu(conv3(x)));
  x = conv_out(torch::gelu(x));                                    // (B, cond_dim, T*4)
  x = F::avg_pool1d(x, F::AvgPool1dFuncOptions(frames_per_token));  // (B, cond_dim, T)
  return x.transpose(1, 2);
}

WavEncoderImpl::WavEncoderImpl(const DenoiserConfig& c)
    : frames_per_token(c.frames_per_token), channels(c.audio_channels) {
  const int w = c.audio_width;
  const int widths[] = {w / 8, w / 4, w / 2, w / 2, w, w};
  const int strides[] = {4, 4, 4, 2, 2, 2};  // product kSamplesPerFrame (512)
  blocks = register_module("blocks", torch::nn::ModuleList());
  int in = c.audio_channels;
  // He initialisation for LeakyReLU(0.2): torch's default (a = sqrt 5) shrinks the variance
  // about threefold per layer, which six layers without BatchNorm turn into an encoder whose
  // output barely depends on the speech at the start of training.
  torch::NoGradGuard no_grad;
  for (int i = 0; i < 6; ++i) {
    Conv1d conv(torch::nn::Conv1dOptions(in, widths[i], 15).stride(strides[i]).padding(7));
    torch::nn::init::kaiming_normal_(conv->weight, 0.2, torch::kFanIn, torch::kLeakyReLU);
    conv->bias.zero_();
    blocks->push_back(conv);
    in = widths[i];
  }
  conv_out = register_module("conv_out", Conv1d(torch::nn::Conv1dOptions(in, c.cond_dim(), 1)));
}

torch::Tensor WavEncoderImpl::forward(const torch::Tensor& audio) {
  const int64_t b = audio.size(0), f = audio.size(1), s = audio.size(2) / channels;
  // (B, F, [ch0 x S | ch1 x S]) -> (B, ch, F * S): the frames' samples back to back per channel.
  auto x = audio.view({b, f, channels, s}).permute({0, 2, 1, 3}).reshape({b, channels, f * s});
  for (const auto& m : *blocks) x = F::leaky_relu(m->as<Conv1d>()->forward(x), F::LeakyReLUFuncOptions().negative_slope(0.2));
  x = conv_out(x);                                                   // (B, cond_dim, F)
  x = F::avg_pool1d(x, F::AvgPool1dFuncOptions(frames_per_token));  // (B, cond_dim, T)
  return x.transpose(1, 2);
}

DenoiserImpl::DenoiserImpl(const DenoiserConfig& c) : config(c) {
  const int P = c.parts, D = c.latent_dim, d = c.d_model, cd = c.cond_dim();
  const double bi = 1.0 / std::sqrt(static_cast<double>(D)), bo = 1.0 / std::sqrt(static_cast<double>(d));
  in_w = register_parameter("in_w", torch::empty({P, D, d}).uniform_(-bi, bi));
  in_b = register_parameter("in_b", torch::empty({P, d}).uniform_(-bi, bi));
  u_w = register_parameter("u_w", torch::empty({P, d, D}).uniform_(-bo, bo));
  u_b = register_parameter("u_b", torch::zeros({P, D}));
  v_w = register_parameter("v_w", torch::empty({P, d, D}).uniform_(-bo, bo));
  v_b = register_parameter("v_b", torch::zeros({P, D}));
  if (c.seed_tokens > 0) seed_proj = register_module("seed_proj", Linear(c.seed_tokens * P * D, d));
  // The t - r embedding starts at zero, so an untrained net first behaves as a function of t.
  time_h = register_module("time_h", Linear(torch::nn::LinearOptions(d, d).bias(false)));
  torch::NoGradGuard no_grad;
  time_h->weight.zero_();
  time_fc1 = register_module("time_fc1", Linear(d, d));
  time_fc2 = register_module("time_fc2", Linear(d, d));
  guide_fc1 = register_module("guide_fc1", Linear(3 * d, d));
  guide_fc2 = register_module("guide_fc2", Linear(d, d));
  fuse = register_module("fuse", Linear(2 * d, d));
  if (c.audio_input == "wav")
    wav_audio = register_module("wav_audio", WavEncoder(c));
  else
    audio = register_module("audio", AudioEncoder(c));
  if (c.affect_condition) {
    emotion = register_module("emotion", torch::nn::Embedding(c.num_emotions + 1, cd));
    emotion->weight.mul_(0.1);
  }
  if (c.speaker_condition) {
    speaker = register_module("speaker", torch::nn::Embedding(c.num_speakers + 1, cd));
    speaker->weight.mul_(0.1);
  }
  null_cond = register_parameter("null_cond", torch::randn({c.tokens, cd}) * 0.1);
  cross = register_module("cross", torch::nn::ModuleList());
  for (int i = 0; i < c.cross_layers; ++i)
    cross->push_back(CrossBlock(cd, c.heads, c.ff * P, c.dropout, c.drop_path, c.cross_rope, c.cond_norm));
  st = register_module("st", torch::nn::ModuleList());
  for (int i = 0; i < c.st_layers; ++i) st->push_back(SpatialTemporalBlock(c, c.drop_path));
  norm_out = register_module("norm_out", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  rope_tokens = Rope(c.tokens, d);
  rope_cross = Rope(c.tokens, cd / c.heads);
  rope_time = Rope(c.tokens, d / c.heads);
  rope_part = Rope(P, d / c.heads);
}

torch::Tensor DenoiserImpl::null_condition(int64_t b) { return null_cond.unsqueeze(0).expand({b, -1, -1}); }

torch::Tensor DenoiserImpl::encode_condition(const Condition& c) {
  const auto& cf = config;
  check_shape(c.audio, {-1, cf.frames(), cf.audio_row()}, "condition audio");
  const int64_t b = c.audio.size(0);
  const auto a = c.audio.to(null_cond.device(), null_cond.scalar_type());
  auto seq = wav_audio ? wav_audio(a) : audio(a);  // (B, T, cond_dim)
  if (cf.affect_condition) seq = seq + emotion(label_index(c.emotion, b, cf.num_emotions, seq.device())).unsqueeze(1);
  if (cf.speaker_condition) seq = seq + speaker(label_index(c.speaker, b, cf.num_speakers, seq.device())).unsqueeze(1);
  if (c.keep.defined()) {
    if (c.keep.dim() != 1 || c.keep.size(0) != b)
      throw std::invalid_argument("denoiser: condition keep has shape " + shape_of(c.keep) + ", expected (" +
                                  std::to_string(b) + ")");
    auto keep = c.keep.to(seq.device());
    keep = keep.scalar_type() == torch::kBool ? keep : keep > 0.5;
    seq = torch::where(keep.view({b, 1, 1}), seq, null_condition(b));
  }
  return seq;
}

DenoiserOutput DenoiserImpl::forward(const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                                     const torch::Tensor& guidance, const torch::Tensor& seed, const Condition& c) {
  return forward_encoded(z, t, r, guidance, seed, encode_condition(c));
}

DenoiserOutput DenoiserImpl::forward_encoded(const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                                             const torch::Tensor& guidance, const torch::Tensor& seed,
                                             const torch::Tensor& cond_seq) {
  const auto& cf = config;
  const int64_t P = cf.parts, T = cf.tokens, D = cf.latent_dim, d = cf.d_model;
  check_shape(z, {-1, P, T, D}, "z");
  const int64_t B = z.size(0);
  check_shape(t, {B}, "t");
  check_shape(r, {B}, "r");
  check_shape(guidance, {B, 3}, "guidance");
  check_shape(cond_seq, {B, T, cf.cond_dim()}, "condition sequence");
  if (cf.seed_tokens > 0) check_shape(seed, {B, cf.seed_tokens, P, D}, "seed");

  auto h = part_linear(z, in_w, in_b);  // (B, P, T, d)
  auto emb = time_fc2(torch::silu(time_fc1(timestep_embedding(t, d) + time_h(timestep_embedding(t - r, d)))));
  // omega enters as 1 - 1/omega (0 for no guidance), as iMF embeds it.
  auto g = guidance.to(t.scalar_type());
  auto gemb = torch::cat({timestep_embedding(1.0 - 1.0 / g.select(1, 0), d), timestep_embedding(g.select(1, 1), d),
                          timestep_embedding(g.select(1, 2), d)},
                         -1);
  emb = emb + guide_fc2(torch::silu(guide_fc1(gemb)));
  if (cf.seed_tokens > 0) emb = emb + seed_proj(seed.reshape({B, -1}));
  h = fuse(torch::cat({h, emb.view({B, 1, 1, d}).expand({B, P, T, d})}, -1));
  h = rope_tokens.apply(h);

  if (!cross->is_empty()) {
    auto hc = h.permute({0, 2, 1, 3}).reshape({B, T, P * d});
    for (const auto& m : *cross) hc = m->as<CrossBlock>()->forward(hc, cond_seq, rope_cross);
    h = hc.view({B, T, P, d}).permute({0, 2, 1, 3});
  }
  for (const auto& m : *st) h = m->as<SpatialTemporalBlock>()->forward(h, rope_time, rope_part);
  h = layer_norm(norm_out, h);
  return {part_linear(h, u_w, u_b), part_linear(h, v_w, v_b)};
}

int64_t count_parameters(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

}  // namespace sh::nn
