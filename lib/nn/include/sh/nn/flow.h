// Training objectives and samplers of the denoiser (includes torch/torch.h).
//
// Conventions (denoiser_config.h): z_t = (1 - t) z_0 + t eps, v = eps - z_0, t = 1 noise.
// Objectives, chosen by DenoiserConfig::objective:
//   imf       improved MeanFlow (the paper; ../shared/reference/generator-and-benchmark.md 4.2):
//             (t, r) from two uniforms ordered, r = max(min, t - delta_max), fm_fraction with
//             r = t; omega = exp(u log(1 + omega_max)), t_min ~ U(t_min_range), t_max ~
//             U(t_max_range) embedded; one no-grad forward (batch 2B) gives the net's v head at
//             h = 0 with the condition and with the null condition; guided target
//             v* = v + (1 - 1/omega_eff)(v_c - v_null) (v* = v for condition-dropped samples);
//             the JVP of u along (tangent, 1, 0) at (z_t, t, r), tangent = v_c (jvp_tangent
//             "model") or v* ("target"); V = u + (t - r) sg(du/dt); loss = lambda_u
//             rho(V, v*) + lambda_v rho(v, v*), v the v head of the same forward; with
//             lambda_delta > 0 also lambda_delta times the adaptively weighted sum of the
//             errors of dV and dv against dv*, d the token-to-token difference ("mse_delta").
//   meanflow  the original MeanFlow: logit-normal (t, r), meanflow_fm_fraction with r = t,
//             target sg(v_g - (t - r) du/dt) with the JVP along (v_g, 1, 0), v_g = v (or the
//             CFG mix with meanflow_omega); u head only.
//   shortcut  GestureLSM's shortcut model in this convention: u(z, t, r = t - d) is the step
//             of size d. Flow matching (d = 0) on 1 - shortcut_fraction of the batch (t from
//             Beta(2, 1.2) on the data-ness 1 - t), self-consistency on the rest: the target of
//             one step of 2d is the mean of two no-grad steps of d.
//   flow      plain flow matching: u(z_t, t, r = t) regresses v.
// rho: per sample the mean squared error over the non-seed positions, adaptively weighted
// L / sg((L + adaptive_eps)^adaptive_p). Condition dropout (cond_dropout) and label dropout
// (emotion_dropout, speaker_dropout: the label set to -1, unknown) on every objective.
// Seed tokens: the first seed_tokens of x0 are fed as `seed` and masked out of the loss.
// Randomness: noise, times, guidance and dropout masks come from the generator passed in;
// drop-path inside the net uses torch's global generator (torch::manual_seed).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include <torch/torch.h>

#include "sh/nn/denoiser.h"

namespace sh::nn {

// A CPU generator for flow_loss and the samplers' callers.
at::Generator make_generator(uint64_t seed);

// The history tokens of a window: x (B, P, T, D) -> (B, h, P, D), contiguous.
torch::Tensor seed_tokens(const torch::Tensor& x, int h);

struct FlowBatch {
  torch::Tensor x0;  // (B, P, T, D) clean latents (encoder output / s_vq)
  Condition cond;    // keep (optional) is combined with the objective's condition dropout
};

struct LossResult {
  torch::Tensor loss;  // scalar, differentiable
  // "loss" and the unweighted per-objective MSEs: imf "mse_u" (of V), "mse_v"; meanflow
  // "mse_u"; shortcut "mse_fm", "mse_sc"; flow "mse_u".
  std::map<std::string, double> scalars;
};

// One training loss of c.objective on batch b. The net should be in train mode for training
// (drop-path); the function itself does not change the mode.
LossResult flow_loss(Denoiser& net, const DenoiserConfig& c, const FlowBatch& b, at::Generator& gen);

struct JvpResult {
  torch::Tensor u, du, v;  // u and v heads at the primal point, du = d/dtau u(z + tau tz, t + tau tt, r)
};
// The exact JVP of the u head with respect to (z, t), r and the condition fixed, by libtorch's
// forward-mode AD. u and v keep their autograd graph (the training loss backpropagates through
// them); du carries none. tangent_t (B).
JvpResult denoiser_jvp(Denoiser& net, const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& r,
                       const torch::Tensor& guidance, const torch::Tensor& seed, const Condition& cond,
                       const torch::Tensor& tangent_z, const torch::Tensor& tangent_t);
// The same with the condition sequence already encoded (DenoiserImpl::encode_condition).
JvpResult denoiser_jvp_encoded(Denoiser& net, const torch::Tensor& z, const torch::Tensor& t,
                               const torch::Tensor& r, const torch::Tensor& guidance, const torch::Tensor& seed,
                               const torch::Tensor& cond_seq, const torch::Tensor& tangent_z,
                               const torch::Tensor& tangent_t);

struct SampleOptions {
  // onestep        z0 = eps - u(eps, t = 1, r = 0)                      (NFE 1)
  // meanflow_steps N MeanFlow steps z_r = z_t - (t - r) u(z_t, t, r) on t = 1 .. 0
  // shortcut       N shortcut steps of d = 1/N (GestureLSM's default 8)
  // euler          N Euler steps of the instantaneous velocity u(z, t, r = t)
  // arkode         SUNDIALS ARKODE explicit adaptive Runge-Kutta on u(z, t, r = t), rtol/atol
  std::string method = "onestep";
  int steps = 1;
  // Guidance. An imf net takes (cfg, t_min, t_max) as input: one forward per step. Other
  // objectives use classic CFG, u_null + cfg (u_c - u_null), one forward of batch 2B per step
  // (cfg 1: no null branch).
  double cfg = 1.8;
  double t_min = 0, t_max = 1;
  // Emotion guidance: u + g (u - u_unknown), u_unknown the same step with the emotion label
  // replaced by the unknown one (trained by label dropout) and the speech kept, so that the
  // label steers against the emotion the speech itself implies. 0: off (no extra forward);
  // otherwise the step's forward runs at batch 2B (or 3B with classic CFG). Needs a model
  // trained with the affective condition.
  double emotion_guidance = 0;
  double rtol = 1e-3, atol = 1e-4;
};

struct SampleStats {
  int nfe = 0;       // network forwards (a CFG pair at batch 2B counts once)
  int steps = 0;     // accepted solver steps
  int rejected = 0;  // arkode: error-test failures
};

// SUNDIALS ARKODE (explicit adaptive Runge-Kutta, Dormand-Prince 5(4)) on dz/dt = f(z, t) from
// t0 to t1 (t1 < t0 allowed) with tolerances rtol/atol. Adds the solver's counts to stats.
torch::Tensor integrate_arkode(std::function<torch::Tensor(const torch::Tensor&, double)> f, const torch::Tensor& z,
                               double t0, double t1, double rtol, double atol, SampleStats* stats = nullptr);

// Inference (no grad; puts the net in eval mode and leaves it so). noise (B, P, T, D), seed
// (B, h, P, D). Returns z0 (B, P, T, D) with the first h tokens clamped to the seed.
torch::Tensor sample(Denoiser& net, const DenoiserConfig& c, const torch::Tensor& noise, const torch::Tensor& seed,
                     const Condition& cond, const SampleOptions& o, SampleStats* stats = nullptr);

}  // namespace sh::nn
