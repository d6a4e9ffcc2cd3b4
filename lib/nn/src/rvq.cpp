#include "sh/nn/rvq.h"

#include <cmath>

namespace sh::nn {
namespace F = torch::nn::functional;
using torch::nn::Conv1dOptions;

ResBlockImpl::ResBlockImpl(int width, int dilation, double dropout) {
  conv1 = register_module("conv1", Conv1d(Conv1dOptions(width, width, 3).dilation(dilation).padding(dilation)));
  conv2 = register_module("conv2", Conv1d(Conv1dOptions(width, width, 1)));
  drop = register_module("drop", torch::nn::Dropout(dropout));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  return x + drop(conv2(torch::relu(conv1(torch::relu(x)))));
}

Resnet1DImpl::Resnet1DImpl(int width, int depth, int growth, double dropout) {
  // Dilations growth^(depth-1) ... growth^0: the widest receptive field first, as the reference.
  for (int i = depth - 1; i >= 0; --i) {
    blocks->push_back(ResBlock(width, static_cast<int>(std::lround(std::pow(growth, i))), dropout));
  }
  register_module("blocks", blocks);
}

torch::Tensor Resnet1DImpl::forward(torch::Tensor x) {
  for (auto& b : *blocks) x = b->as<ResBlock>()->forward(x);
  return x;
}

EncoderImpl::EncoderImpl(int in_dims, const RvqModelConfig& c) {
  const int w = c.width;
  net->push_back(Conv1d(Conv1dOptions(in_dims, w, 3).padding(1)));
  net->push_back(torch::nn::ReLU());
  for (int i = 0; i < c.down_t; ++i) {
    net->push_back(Conv1d(Conv1dOptions(w, w, 4).stride(2).padding(1)));
    net->push_back(Resnet1D(w, c.depth, c.dilation_growth, c.res_dropout));
  }
  net->push_back(Conv1d(Conv1dOptions(w, c.code_dim, 3).padding(1)));
  register_module("net", net);
}

namespace {
torch::Tensor run_layers(torch::nn::Sequential& net, torch::Tensor x) {
  for (auto& layer : *net) x = layer.forward(x);
  return x;
}
}  // namespace

torch::Tensor EncoderImpl::forward(torch::Tensor x) { return run_layers(net, x); }

DecoderImpl::DecoderImpl(int out_dims, const RvqModelConfig& c) {
  const int w = c.width;
  net->push_back(Conv1d(Conv1dOptions(c.code_dim, w, 3).padding(1)));
  net->push_back(torch::nn::ReLU());
  for (int i = 0; i < c.down_t; ++i) {
    net->push_back(Resnet1D(w, c.depth, c.dilation_growth, c.res_dropout));
    net->push_back(torch::nn::Upsample(
        torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0}).mode(torch::kNearest)));
    net->push_back(Conv1d(Conv1dOptions(w, w, 3).padding(1)));
  }
  net->push_back(Conv1d(Conv1dOptions(w, w, 3).padding(1)));
  net->push_back(torch::nn::ReLU());
  net->push_back(Conv1d(Conv1dOptions(w, out_dims, 3).padding(1)));
  register_module("net", net);
}

torch::Tensor DecoderImpl::forward(torch::Tensor x) { return run_layers(net, x); }

QuantizerImpl::QuantizerImpl(const RvqModelConfig& c) : config(c) {
  const int K = c.codebook_size, D = c.code_dim;
  proj = register_module("proj", torch::nn::Linear(D, D));
  // Identity at the start: the EMA moves raw codes to the mean of their vectors, so the codes
  // are right from step 1; the projection then learns corrections through the commit loss.
  {
    torch::NoGradGuard no_grad;
    proj->weight.copy_(torch::eye(D));
    proj->bias.zero_();
  }
  codebook = register_buffer("codebook", torch::zeros({K, D}));
  code_sum = register_buffer("code_sum", torch::zeros({K, D}));
  code_count = register_buffer("code_count", torch::zeros({K}));
  inited = register_buffer("inited", torch::zeros({}));
}

// On a copy: the EMA update below changes the codebook in place, and autograd keeps the
// projection's input for the backward pass.
torch::Tensor QuantizerImpl::projected_codebook() { return proj(codebook.clone()); }

namespace {

// Squared distances (N, K) between vectors and codes.
torch::Tensor distances(const torch::Tensor& x, const torch::Tensor& cb) {
  return x.pow(2).sum(1, true) - 2 * torch::mm(x, cb.t()) + cb.pow(2).sum(1).unsqueeze(0);
}

double perplexity_of(const torch::Tensor& codes, int64_t k) {
  const torch::Tensor counts = torch::bincount(codes.to(torch::kCPU), {}, k).to(torch::kFloat64);
  const torch::Tensor p = counts / std::max<double>(1.0, counts.sum().item<double>());
  return std::exp(-(p * torch::log(p + 1e-12)).sum().item<double>());
}

}  // namespace

QuantizerImpl::InferenceCodebook QuantizerImpl::inference_codebook() {
  if (is_training() || torch::GradMode::is_enabled()) {
    const torch::Tensor cb = projected_codebook();
    return {cb, cb.pow(2).sum(1)};
  }
  std::vector<int64_t> key;
  for (const torch::Tensor* t : {&codebook, &proj->weight, &proj->bias}) {
    key.push_back(reinterpret_cast<int64_t>(t->data_ptr()));
    key.push_back(t->is_inference() ? -1 : static_cast<int64_t>(t->_version()));
    key.push_back(static_cast<int64_t>(t->scalar_type()));
  }
  const std::lock_guard<std::mutex> lock(cache_mutex_);
  if (!cached_.codes.defined() || key != cached_key_) {
    const torch::Tensor cb = projected_codebook();
    cached_ = {cb, cb.pow(2).sum(1)};
    cached_key_ = std::move(key);
  }
  return cached_;
}

torch::Tensor QuantizerImpl::nearest(const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  const InferenceCodebook cb = inference_codebook();
  // |x - c|^2 = |x|^2 - 2 x.c + |c|^2, and |x|^2 is the same for every code: one addmm.
  return torch::addmm(cb.norms, x, cb.codes.t(), 1.0, -2.0).argmin(1);
}

torch::Tensor QuantizerImpl::lookup(const torch::Tensor& codes) {
  return inference_codebook().codes.index_select(0, codes);
}

QuantizeResult QuantizerImpl::forward(const torch::Tensor& x) {
  const int64_t K = config.codebook_size, N = x.size(0);
  const torch::Tensor xd = x.detach();
  if (is_training() && inited.item<float>() == 0.0f) {
    torch::NoGradGuard no_grad;
    torch::Tensor pool = xd;
    if (N < K) {
      // Too few vectors for distinct codes: tile them with a little noise.
      pool = xd.repeat({(K + N - 1) / N, 1});
      pool = pool + torch::randn_like(pool) * (0.01 / std::sqrt(double(config.code_dim)));
    }
    const torch::Tensor init = pool.index_select(0, torch::randperm(pool.size(0), torch::dtype(torch::kLong).device(x.device())).slice(0, 0, K));
    codebook.copy_(init);
    code_sum.copy_(init);
    code_count.fill_(1.0);
    inited.fill_(1.0);
  }
  QuantizeResult r;
  const torch::Tensor cb = projected_codebook();
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor dist = distances(xd, cb.detach());
    if (is_training() && config.gumbel_tau > 0) {
      const torch::Tensor u = torch::rand_like(dist).clamp(1e-10, 1.0 - 1e-7);
      r.codes = (-dist / config.gumbel_tau - torch::log(-torch::log(u))).argmax(1);
    } else {
      r.codes = dist.argmin(1);
    }
  }
  r.quantized = cb.index_select(0, r.codes);
  r.loss = F::mse_loss(x, r.quantized.detach()) + F::mse_loss(xd, r.quantized);
  r.perplexity = perplexity_of(r.codes, K);
  if (is_training()) {
    torch::NoGradGuard no_grad;
    const double mu = config.ema_decay;
    const torch::Tensor batch_sum = torch::zeros_like(code_sum).index_add_(0, r.codes, xd);
    const torch::Tensor batch_count = torch::bincount(r.codes, {}, K).to(code_count.dtype());
    code_sum.mul_(mu).add_(batch_sum, 1.0 - mu);
    code_count.mul_(mu).add_(batch_count, 1.0 - mu);
    const torch::Tensor alive = code_count >= config.dead_code_threshold;
    const torch::Tensor random = xd.index_select(0, torch::randint(N, {K}, torch::dtype(torch::kLong).device(x.device())));
    const torch::Tensor updated = code_sum / code_count.clamp_min(1e-12).unsqueeze(1);
    codebook.copy_(torch::where(alive.unsqueeze(1), updated, random));
    code_sum.copy_(torch::where(alive.unsqueeze(1), code_sum, random));
    code_count.copy_(torch::where(alive, code_count, torch::ones_like(code_count)));
    r.resets = K - alive.sum().item<int64_t>();
  }
  return r;
}

ResidualVqImpl::ResidualVqImpl(const RvqModelConfig& c) : config(c) {
  for (int s = 0; s < c.num_quantizers; ++s) {
    stages.push_back(Quantizer(c));
    list->push_back(stages.back());
  }
  register_module("stages", list);
}

RvqResult ResidualVqImpl::forward(const torch::Tensor& x) {
  const int64_t B = x.size(0), D = x.size(1), T = x.size(2);
  const int S = config.num_quantizers;
  const torch::Tensor flat = x.permute({0, 2, 1}).reshape({B * T, D});
  RvqResult r;
  r.active = S;
  if (is_training() && config.quantizer_dropout > 0 &&
      torch::rand({1}).item<double>() < config.quantizer_dropout) {
    r.active = static_cast<int>(torch::randint(S, {1}).item<int64_t>()) + 1;
  }
  torch::Tensor residual = flat;
  torch::Tensor qsum = torch::zeros_like(flat);
  torch::Tensor codes = torch::full({B * T, S}, -1, torch::dtype(torch::kLong).device(x.device()));
  torch::Tensor commit = torch::zeros({}, x.options());
  for (int s = 0; s < r.active; ++s) {
    QuantizeResult q = stages[s]->forward(residual);
    residual = residual - q.quantized.detach();
    qsum = qsum + q.quantized;
    commit = commit + q.loss;
    codes.select(1, s).copy_(q.codes);
    r.perplexity.push_back(q.perplexity);
    r.resets += q.resets;
  }
  r.commit = commit / double(r.active);
  // Straight through: the value of the codes, the gradient of the encoder output.
  const torch::Tensor out = flat + (qsum - flat).detach();
  r.quantized = out.reshape({B, T, D}).permute({0, 2, 1});
  r.codes = codes.reshape({B, T, S});
  return r;
}

torch::Tensor ResidualVqImpl::quantize_codes(const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  const int64_t B = x.size(0), D = x.size(1), T = x.size(2);
  torch::Tensor residual = x.permute({0, 2, 1}).reshape({B * T, D});
  std::vector<torch::Tensor> codes;
  for (auto& stage : stages) {
    const torch::Tensor c = stage->nearest(residual);
    residual = residual - stage->lookup(c);
    codes.push_back(c);
  }
  return torch::stack(codes, 1).reshape({B, T, -1});
}

torch::Tensor ResidualVqImpl::decode_codes(const torch::Tensor& codes) {
  const int64_t B = codes.size(0), T = codes.size(1);
  const torch::Tensor flat = codes.reshape({B * T, -1});
  torch::Tensor sum;
  for (int s = 0; s < static_cast<int>(stages.size()) && s < flat.size(1); ++s) {
    const torch::Tensor q = stages[s]->lookup(flat.select(1, s).clamp_min(0));
    // A stage skipped (code -1) adds nothing.
    const torch::Tensor used = (flat.select(1, s) >= 0).unsqueeze(1).to(q.dtype());
    sum = sum.defined() ? sum + q * used : q * used;
  }
  return sum.reshape({B, T, -1}).permute({0, 2, 1});
}

RvqVaeImpl::RvqVaeImpl(int dims_, const RvqModelConfig& c) : dims(dims_), config(c) {
  encoder = register_module("encoder", Encoder(dims_, c));
  rvq = register_module("rvq", ResidualVq(c));
  decoder = register_module("decoder", Decoder(dims_, c));
}

VaeResult RvqVaeImpl::forward(const torch::Tensor& x) {
  VaeResult r;
  const torch::Tensor z = encoder(x.permute({0, 2, 1}));
  r.rvq = rvq->forward(z);
  r.recon = decoder(r.rvq.quantized).permute({0, 2, 1});
  r.recon_loss = F::smooth_l1_loss(r.recon, x);
  r.commit = r.rvq.commit;
  r.loss = r.recon_loss + config.commit_weight * r.commit;
  return r;
}

torch::Tensor RvqVaeImpl::encode_latent(const torch::Tensor& x) {
  return (encoder(x.permute({0, 2, 1})) / config.latent_scale).permute({0, 2, 1});
}

torch::Tensor RvqVaeImpl::encode_codes(const torch::Tensor& x) {
  return rvq->quantize_codes(encoder(x.permute({0, 2, 1})));
}

torch::Tensor RvqVaeImpl::decode_latent(const torch::Tensor& z) {
  return decode_codes(rvq->quantize_codes((z * config.latent_scale).permute({0, 2, 1})));
}

torch::Tensor RvqVaeImpl::decode_codes(const torch::Tensor& codes) {
  return decoder(rvq->decode_codes(codes)).permute({0, 2, 1});
}

std::vector<std::pair<std::string, torch::Tensor>> state_tensors(const torch::nn::Module& m) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : m.named_parameters(true)) out.emplace_back(p.key(), p.value());
  for (const auto& b : m.named_buffers(true)) out.emplace_back(b.key(), b.value());
  return out;
}

}  // namespace sh::nn
