#include "sh/nn/flow.h"

#include <ATen/CPUGeneratorImpl.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <stdexcept>

namespace sh::nn {
namespace {

using torch::indexing::Slice;

// Leaves the forward-AD level even when the forward throws.
struct DualLevel {
  DualLevel() : level(torch::autograd::forward_ad::enter_dual_level()) {}
  ~DualLevel() { torch::autograd::forward_ad::exit_dual_level(level); }
  uint64_t level;
};

torch::Tensor rand_b(int64_t b, at::Generator& gen, const torch::TensorOptions& o) {
  return torch::rand({b}, gen, torch::kDouble).to(o.device(), o.dtype());
}

torch::Tensor expand4(const torch::Tensor& x) { return x.view({-1, 1, 1, 1}); }

// (B, 3) guidance rows (omega, t_min, t_max).
torch::Tensor guidance_rows(const torch::Tensor& omega, const torch::Tensor& tmin, const torch::Tensor& tmax) {
  return torch::stack({omega, tmin, tmax}, 1);
}
torch::Tensor no_guidance(int64_t b, const torch::TensorOptions& o) {
  return guidance_rows(torch::ones({b}, o), torch::zeros({b}, o), torch::ones({b}, o));
}

// Per-sample loss over the non-seed positions: (B) mean squared error.
torch::Tensor sample_mse(const torch::Tensor& pred, const torch::Tensor& target, int h) {
  auto e = (pred - target).narrow(2, h, pred.size(2) - h);
  return e.pow(2).flatten(1).mean(1);
}

// L / sg((L + eps)^p): p = 0 is the plain mean.
torch::Tensor adaptive(const torch::Tensor& l, const DenoiserConfig& c) {
  if (c.adaptive_p == 0) return l;
  return l / torch::pow(l.detach() + c.adaptive_eps, c.adaptive_p);
}

// Condition dropout combined with the batch's own keep.
torch::Tensor keep_mask(const FlowBatch& b, const DenoiserConfig& c, at::Generator& gen) {
  const int64_t n = b.x0.size(0);
  auto keep = torch::rand({n}, gen, torch::kDouble) >= c.cond_dropout;
  keep = keep.to(b.x0.device());
  if (b.cond.keep.defined()) {
    auto k = b.cond.keep.to(b.x0.device());
    keep = keep & (k.scalar_type() == torch::kBool ? k : k > 0.5);
  }
  return keep;
}

// Label dropout: each label replaced by -1 (the "unknown" row) with its own probability.
torch::Tensor drop_labels(const torch::Tensor& labels, double p, at::Generator& gen) {
  if (!labels.defined() || p <= 0) return labels;
  const auto drop = (torch::rand({labels.size(0)}, gen, torch::kDouble) < p).to(labels.device());
  return torch::where(drop, torch::full_like(labels, -1), labels);
}

// The condition a training step sees: the batch's, with condition and label dropout.
Condition training_condition(const FlowBatch& b, const DenoiserConfig& c, const torch::Tensor& keep,
                             at::Generator& gen) {
  Condition cond = b.cond;
  cond.keep = keep;
  cond.emotion = drop_labels(b.cond.emotion, c.emotion_dropout, gen);
  cond.speaker = drop_labels(b.cond.speaker, c.speaker_dropout, gen);
  return cond;
}

// (t, r) with r <= t by c's sampler; the first n_fm samples get r = t.
std::pair<torch::Tensor, torch::Tensor> sample_tr(const DenoiserConfig& c, int64_t b, int64_t n_fm, at::Generator& gen,
                                                  const torch::TensorOptions& o) {
  torch::Tensor a, bb;
  if (c.resolved_time_sampler() == "logit_normal") {
    a = torch::sigmoid(torch::randn({b}, gen, torch::kDouble) * c.p_std + c.p_mean);
    bb = torch::sigmoid(torch::randn({b}, gen, torch::kDouble) * c.p_std + c.p_mean);
  } else {
    a = torch::rand({b}, gen, torch::kDouble);
    bb = torch::rand({b}, gen, torch::kDouble);
  }
  auto t = torch::maximum(a, bb);
  auto r = torch::maximum(torch::minimum(a, bb), t - c.delta_max);
  if (n_fm > 0) r.narrow(0, 0, n_fm).copy_(t.narrow(0, 0, n_fm));
  return {t.to(o.device(), o.dtype()), r.to(o.device(), o.dtype())};
}

int64_t share(double fraction, int64_t b) { return std::min<int64_t>(b, std::llround(fraction * b)); }

LossResult imf_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen) {
  const auto& x0 = b.x0;
  const int64_t B = x0.size(0);
  const auto o = x0.options();
  const int h = c.seed_tokens;
  auto eps = torch::randn(x0.sizes(), gen, torch::kDouble).to(o.device(), o.dtype());
  const int64_t n_fm = share(c.fm_fraction, B);
  auto [t, r] = sample_tr(c, B, n_fm, gen, o);
  // Guidance scale and interval; flow-matching samples get the whole interval.
  auto omega = torch::exp(rand_b(B, gen, o) * std::log1p(c.omega_max));
  auto tmin = c.t_min_range[0] + (c.t_min_range[1] - c.t_min_range[0]) * rand_b(B, gen, o);
  auto tmax = c.t_max_range[0] + (c.t_max_range[1] - c.t_max_range[0]) * rand_b(B, gen, o);
  if (n_fm > 0) {
    tmin.narrow(0, 0, n_fm).fill_(0.0);
    tmax.narrow(0, 0, n_fm).fill_(1.0);
  }
  auto omega_eff = torch::where((t >= tmin) & (t <= tmax), omega, torch::ones_like(omega));
  auto guidance = guidance_rows(omega, tmin, tmax);
  auto keep = keep_mask(b, c, gen);

  auto zt = expand4(1 - t) * x0 + expand4(t) * eps;
  auto v = eps - x0;
  auto seed = seed_tokens(x0, h);
  const Condition cond = training_condition(b, c, keep, gen);
  auto cond_seq = net->encode_condition(cond);  // the condition encoder learns through u and v

  // The net's own instantaneous velocity (v head at h = 0) with the condition and with the null
  // condition, one forward of batch 2B without gradient.
  torch::Tensor v_c, v_null;
  {
    torch::NoGradGuard no_grad;
    auto out = net->forward_encoded(torch::cat({zt, zt}), torch::cat({t, t}), torch::cat({t, t}),
                                    torch::cat({guidance, no_guidance(B, o)}), torch::cat({seed, seed}),
                                    torch::cat({cond_seq.detach(), net->null_condition(B)}));
    v_c = out.v.narrow(0, 0, B);
    v_null = out.v.narrow(0, B, B);
  }
  auto w = expand4(1.0 - 1.0 / omega_eff);
  auto v_target = torch::where(expand4(keep), v + w * (v_c - v_null), v).detach();
  const auto& tangent = c.jvp_tangent == "model" ? v_c : v_target;
  auto jvp = denoiser_jvp_encoded(net, zt, t, r, guidance, seed, cond_seq, tangent, torch::ones_like(t));
  auto V = jvp.u + expand4(t - r) * jvp.du;
  auto lu = sample_mse(V, v_target, h), lv = sample_mse(jvp.v, v_target, h);
  auto per_sample = c.lambda_u * adaptive(lu, c) + c.lambda_v * adaptive(lv, c);
  std::map<std::string, double> scalars{{"mse_u", lu.mean().item<double>()}, {"mse_v", lv.mean().item<double>()}};
  if (c.lambda_delta > 0) {
    // Differences along the token axis between non-seed tokens (difference k is token k+1
    // minus token k; the seed positions' predictions are not trained, so none enters).
    const auto delta = [&](const torch::Tensor& x) { return x.narrow(2, 1, x.size(2) - 1) - x.narrow(2, 0, x.size(2) - 1); };
    auto ld = sample_mse(delta(V), delta(v_target), h) + sample_mse(delta(jvp.v), delta(v_target), h);
    per_sample = per_sample + c.lambda_delta * adaptive(ld, c);
    scalars["mse_delta"] = ld.mean().item<double>();
  }
  auto loss = per_sample.mean();
  scalars["loss"] = loss.item<double>();
  return {loss, scalars};
}

LossResult meanflow_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen) {
  const auto& x0 = b.x0;
  const int64_t B = x0.size(0);
  const auto o = x0.options();
  const int h = c.seed_tokens;
  auto eps = torch::randn(x0.sizes(), gen, torch::kDouble).to(o.device(), o.dtype());
  auto [t, r] = sample_tr(c, B, share(c.meanflow_fm_fraction, B), gen, o);
  auto keep = keep_mask(b, c, gen);
  auto zt = expand4(1 - t) * x0 + expand4(t) * eps;
  auto v = eps - x0;
  auto seed = seed_tokens(x0, h);
  auto guidance = no_guidance(B, o);
  const Condition cond = training_condition(b, c, keep, gen);
  auto cond_seq = net->encode_condition(cond);
  auto v_g = v;
  if (c.meanflow_omega != 1.0) {
    torch::NoGradGuard no_grad;
    auto v_u = net->forward_encoded(zt, t, t, guidance, seed, net->null_condition(B)).u;
    v_g = torch::where(expand4(keep), v_u + c.meanflow_omega * (v - v_u), v);
  }
  auto jvp = denoiser_jvp_encoded(net, zt, t, r, guidance, seed, cond_seq, v_g, torch::ones_like(t));
  auto target = (v_g - expand4((t - r).clamp(0, 1)) * jvp.du).detach();
  auto lu = sample_mse(jvp.u, target, h);
  auto loss = adaptive(lu, c).mean();
  return {loss, {{"loss", loss.item<double>()}, {"mse_u", lu.mean().item<double>()}}};
}

LossResult shortcut_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen) {
  const auto& x0 = b.x0;
  const int64_t B = x0.size(0);
  const auto o = x0.options();
  const int h = c.seed_tokens;
  const int64_t n_sc = share(c.shortcut_fraction, B), n_fm = B - n_sc;
  auto eps = torch::randn(x0.sizes(), gen, torch::kDouble).to(o.device(), o.dtype());
  // Flow matching: data-ness s ~ Beta(2, 1.2) (GestureLSM), t = 1 - s, step 0.
  auto ga = torch::_standard_gamma(torch::full({B}, 2.0, torch::kDouble), gen);
  auto gb = torch::_standard_gamma(torch::full({B}, 1.2, torch::kDouble), gen);
  auto t = (1.0 - ga / (ga + gb)).clamp(1e-5, 1 - 1e-5);
  auto step = torch::zeros({B}, torch::kDouble);
  // Self-consistency: a step of 2d = 2^-k, t uniform in [2d, 1].
  if (n_sc > 0) {
    auto k = torch::randint(0, c.shortcut_levels, {n_sc}, gen, torch::kLong).to(torch::kDouble);
    auto big = torch::pow(2.0, -k);
    step.narrow(0, n_fm, n_sc).copy_(big);
    t.narrow(0, n_fm, n_sc).copy_(big + (1 - big) * torch::rand({n_sc}, gen, torch::kDouble));
  }
  t = t.to(o.device(), o.dtype());
  step = step.to(o.device(), o.dtype());
  auto keep = keep_mask(b, c, gen);
  auto zt = expand4(1 - t) * x0 + expand4(t) * eps;
  auto target = eps - x0;
  auto seed = seed_tokens(x0, h);
  auto guidance = no_guidance(B, o);
  const Condition cond = training_condition(b, c, keep, gen);
  auto cond_seq = net->encode_condition(cond);
  if (n_sc > 0) {
    torch::NoGradGuard no_grad;
    auto zs = zt.narrow(0, n_fm, n_sc), ts = t.narrow(0, n_fm, n_sc), d = step.narrow(0, n_fm, n_sc) / 2;
    auto gs = guidance.narrow(0, n_fm, n_sc), ss = seed.narrow(0, n_fm, n_sc);
    auto cs = cond_seq.detach().narrow(0, n_fm, n_sc);
    auto s1 = net->forward_encoded(zs, ts, ts - d, gs, ss, cs).u;
    auto zm = zs - expand4(d) * s1;
    auto s2 = net->forward_encoded(zm, ts - d, ts - 2 * d, gs, ss, cs).u;
    target = target.clone();
    target.narrow(0, n_fm, n_sc).copy_((s1 + s2) / 2);
  }
  auto pred = net->forward_encoded(zt, t, t - step, guidance, seed, cond_seq).u;
  auto l = sample_mse(pred, target.detach(), h);
  auto loss = adaptive(l, c).mean();
  LossResult res{loss, {{"loss", loss.item<double>()}}};
  if (n_fm > 0) res.scalars["mse_fm"] = l.narrow(0, 0, n_fm).mean().item<double>();
  if (n_sc > 0) res.scalars["mse_sc"] = l.narrow(0, n_fm, n_sc).mean().item<double>();
  return res;
}

LossResult plain_flow_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen) {
  const auto& x0 = b.x0;
  const int64_t B = x0.size(0);
  const auto o = x0.options();
  const int h = c.seed_tokens;
  auto eps = torch::randn(x0.sizes(), gen, torch::kDouble).to(o.device(), o.dtype());
  auto t = sample_tr(c, B, B, gen, o).first;
  auto keep = keep_mask(b, c, gen);
  auto zt = expand4(1 - t) * x0 + expand4(t) * eps;
  const Condition cond = training_condition(b, c, keep, gen);
  auto pred = net->forward_encoded(zt, t, t, no_guidance(B, o), seed_tokens(x0, h), net->encode_condition(cond)).u;
  auto l = sample_mse(pred, eps - x0, h);
  auto loss = adaptive(l, c).mean();
  return {loss, {{"loss", loss.item<double>()}, {"mse_u", l.mean().item<double>()}}};
}

// ---- samplers

// k copies of x stacked on the batch axis (an empty seed stays empty).
torch::Tensor repeat_rows(const torch::Tensor& x, int k) {
  return x.defined() && x.numel() ? torch::cat(std::vector<torch::Tensor>(static_cast<size_t>(k), x)) : x;
}

struct Field {
  explicit Field(Denoiser& n) : net(n) {}
  Denoiser& net;
  // For one forward of batch branches x B: the condition first, then the null condition (classic
  // CFG), then the condition with an unknown emotion (emotion guidance).
  torch::Tensor seed, guidance, cond_seq;
  bool cfg_pair = false;
  double cfg = 1;
  double emotion_guidance = 0;
  int64_t b = 0;
  int nfe = 0;

  int branches() const { return 1 + (cfg_pair ? 1 : 0) + (emotion_guidance != 0 ? 1 : 0); }

  // u(z, t, r), guided.
  torch::Tensor operator()(const torch::Tensor& z, double t, double r) {
    ++nfe;
    const auto o = z.options();
    const int k = branches();
    if (k == 1) {
      return net->forward_encoded(z, torch::full({b}, t, o), torch::full({b}, r, o), guidance, seed, cond_seq).u;
    }
    auto u = net->forward_encoded(repeat_rows(z, k), torch::full({k * b}, t, o), torch::full({k * b}, r, o), guidance,
                                  seed, cond_seq)
                 .u;
    auto uc = u.narrow(0, 0, b);
    auto out = uc;
    if (cfg_pair) {
      auto un = u.narrow(0, b, b);
      out = un + cfg * (uc - un);
    }
    if (emotion_guidance != 0) out = out + emotion_guidance * (uc - u.narrow(0, (k - 1) * b, b));
    return out;
  }
};

struct ArkodeData {
  std::function<torch::Tensor(const torch::Tensor&, double)>* f;
  std::vector<int64_t> shape;
  torch::ScalarType dtype;
  std::string error;
};

int arkode_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<ArkodeData*>(user);
  try {
    auto z = torch::from_blob(N_VGetArrayPointer(y), d->shape, torch::kDouble).to(d->dtype);
    auto u = (*d->f)(z, t).to(torch::kDouble).contiguous();
    std::memcpy(N_VGetArrayPointer(ydot), u.data_ptr<double>(), sizeof(double) * static_cast<size_t>(u.numel()));
    return 0;
  } catch (const std::exception& e) {
    d->error = e.what();
    return -1;  // unrecoverable
  }
}

}  // namespace

at::Generator make_generator(uint64_t seed) { return at::make_generator<at::CPUGeneratorImpl>(seed); }

torch::Tensor seed_tokens(const torch::Tensor& x, int h) {
  return x.narrow(2, 0, h).permute({0, 2, 1, 3}).contiguous();
}

LossResult flow_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen) {
  if (!b.x0.defined() || b.x0.dim() != 4) throw std::invalid_argument("flow_loss: x0 must be (B, P, T, D)");
  if (c.objective == "imf") return imf_loss(net, c, b, gen);
  if (c.objective == "meanflow") return meanflow_loss(net, c, b, gen);
  if (c.objective == "shortcut") return shortcut_loss(net, c, b, gen);
  if (c.objective == "flow") return plain_flow_loss(net, c, b, gen);
  throw std::invalid_argument("flow_loss: unknown objective '" + c.objective + "'");
}

JvpResult denoiser_jvp(Denoiser& net, const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                       const torch::Tensor& guidance, const torch::Tensor& seed, const Condition& cond,
                       const torch::Tensor& tangent_z, const torch::Tensor& tangent_t) {
  return denoiser_jvp_encoded(net, z, t, r, guidance, seed, net->encode_condition(cond), tangent_z, tangent_t);
}

JvpResult denoiser_jvp_encoded(Denoiser& net, const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                               const torch::Tensor& guidance, const torch::Tensor& seed, const torch::Tensor& cond_seq,
                               const torch::Tensor& tangent_z, const torch::Tensor& tangent_t) {
  JvpResult res;
  DualLevel level;
  const auto lv = static_cast<int64_t>(level.level);
  auto zd = at::_make_dual(z, tangent_z.to(z.scalar_type()).detach(), lv);
  auto td = at::_make_dual(t, tangent_t.to(t.scalar_type()).detach(), lv);
  auto out = net->forward_encoded(zd, td, r, guidance, seed, cond_seq);
  auto u = at::_unpack_dual(out.u, lv);
  // Copies, so the results outlive the dual level; du carries no graph (it is stop-gradiented).
  res.u = std::get<0>(u).clone();
  res.du = std::get<1>(u).detach().clone();
  res.v = std::get<0>(at::_unpack_dual(out.v, lv)).clone();
  if (!res.du.defined()) res.du = torch::zeros_like(res.u.detach());
  return res;
}

torch::Tensor integrate_arkode(std::function<torch::Tensor(const torch::Tensor&, double)> f, const torch::Tensor& z,
                               double t0, double t1, double rtol, double atol, SampleStats* stats) {
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("arkode: SUNContext_Create failed");
  auto y0 = z.to(torch::kDouble).contiguous().clone();
  N_Vector y = N_VMake_Serial(static_cast<sunindextype>(y0.numel()), y0.data_ptr<double>(), ctx);
  ArkodeData data{&f, z.sizes().vec(), z.scalar_type(), {}};
  void* mem = ERKStepCreate(arkode_rhs, t0, y, ctx);
  auto cleanup = [&] {
    ERKStepFree(&mem);
    N_VDestroy(y);
    SUNContext_Free(&ctx);
  };
  int flag = mem ? 0 : -1;
  if (!flag) flag = ERKStepSetUserData(mem, &data);
  // Dormand-Prince 5(4), the adaptive solver flow-matching code usually runs (dopri5).
  if (!flag) flag = ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5);
  if (!flag) flag = ERKStepSStolerances(mem, rtol, atol);
  if (!flag) flag = ERKStepSetStopTime(mem, t1);
  if (!flag) flag = ERKStepSetMaxNumSteps(mem, 10000);
  if (flag) {
    cleanup();
    throw std::runtime_error("arkode: setup failed (" + std::to_string(flag) + ")");
  }
  sunrealtype tret = t0;
  flag = ERKStepEvolve(mem, t1, y, &tret, ARK_NORMAL);
  long nfe = 0, steps = 0, fails = 0;
  ERKStepGetNumRhsEvals(mem, &nfe);
  ERKStepGetNumSteps(mem, &steps);
  ERKStepGetNumErrTestFails(mem, &fails);
  cleanup();
  if (flag < 0)
    throw std::runtime_error("arkode: integration failed (" + std::to_string(flag) + ")" +
                             (data.error.empty() ? "" : ": " + data.error));
  if (stats) {
    stats->nfe += static_cast<int>(nfe);
    stats->steps += static_cast<int>(steps);
    stats->rejected += static_cast<int>(fails);
  }
  return y0.to(z.scalar_type());
}

// The sampler proper, run in inference mode by sample().
static torch::Tensor sample_inference(Denoiser& net, const DenoiserConfig& c, const torch::Tensor& noise,
                               const torch::Tensor& seed, const Condition& cond, const SampleOptions& o,
                               SampleStats& local) {
  torch::Tensor z;
  const int64_t B = noise.size(0);
  const auto to = noise.options();
  Field f(net);
  f.b = B;
  f.cfg = o.cfg;
  f.emotion_guidance = o.emotion_guidance;
  if (o.emotion_guidance != 0 && !c.affect_condition) {
    throw std::invalid_argument("emotion guidance needs a model trained with the affective condition");
  }
  std::vector<torch::Tensor> seqs{net->encode_condition(cond)};
  if (c.objective != "imf" && o.cfg != 1.0) {
    f.cfg_pair = true;
    seqs.push_back(net->null_condition(B));
  }
  if (o.emotion_guidance != 0) {
    Condition unknown = cond;
    unknown.emotion = torch::Tensor();  // undefined: all unknown
    seqs.push_back(net->encode_condition(unknown));
  }
  const int k = f.branches();
  f.guidance = c.objective == "imf" ? guidance_rows(torch::full({k * B}, o.cfg, to), torch::full({k * B}, o.t_min, to),
                                                    torch::full({k * B}, o.t_max, to))
                                    : no_guidance(k * B, to);
  f.seed = repeat_rows(seed, k);
  f.cond_seq = k == 1 ? seqs[0] : torch::cat(seqs);
  const int n = std::max(1, o.steps);
  z = noise;
  if (o.method == "onestep") {
    z = noise - f(noise, 1.0, 0.0);
    local.steps = 1;
  } else if (o.method == "meanflow_steps" || o.method == "shortcut") {
    for (int i = 0; i < n; ++i) {
      const double t = 1.0 - static_cast<double>(i) / n, r = 1.0 - static_cast<double>(i + 1) / n;
      z = z - (t - r) * f(z, t, r);
    }
    local.steps = n;
  } else if (o.method == "euler") {
    for (int i = 0; i < n; ++i) {
      const double t = 1.0 - static_cast<double>(i) / n, r = 1.0 - static_cast<double>(i + 1) / n;
      z = z - (t - r) * f(z, t, t);
    }
    local.steps = n;
  } else if (o.method == "arkode") {
    std::function<torch::Tensor(const torch::Tensor&, double)> rhs = [&](const torch::Tensor& x, double t) {
      return f(x, t, t);
    };
    z = integrate_arkode(rhs, noise, 1.0, 0.0, o.rtol, o.atol, &local);
  } else {
    throw std::invalid_argument("sample: unknown method '" + o.method +
                                "' (onestep, meanflow_steps, shortcut, euler, arkode)");
  }
  local.nfe = f.nfe;
  if (c.seed_tokens > 0 && seed.defined()) {
    z = z.clone();
    z.narrow(2, 0, c.seed_tokens).copy_(seed.permute({0, 2, 1, 3}));
  }
  return z;
}

torch::Tensor sample(Denoiser& net, const DenoiserConfig& c, const torch::Tensor& noise, const torch::Tensor& seed,
                     const Condition& cond, const SampleOptions& o, SampleStats* stats) {
  net->eval();
  SampleStats local;
  torch::Tensor z;
  {
    // Inference mode skips autograd bookkeeping on every op; the result is cloned outside it so
    // callers get an ordinary tensor they may modify in place.
    c10::InferenceMode inference;
    z = sample_inference(net, c, noise, seed, cond, o, local);
  }
  if (stats) *stats = local;
  return z.clone();
}

}  // namespace sh::nn
