// Configuration of the speech-to-motion denoiser and its training objective (torch-free).
//
// The config is one flat JSON mapping (keys = the field names below, plus "profile"); the
// profile picks the defaults the file's values then override:
//   paper  the paper's generator (d 256, ff 1024, 4 heads, 3 cross-attention layers and 8
//          spatial-temporal blocks; ../shared/reference/paper-socialhumanoid.tex III-A and the
//          supplementary table) with the improved MeanFlow objective
//   cpu    d 128, ff 512, 2 cross + 4 spatial-temporal: trains in hours on 2 cores
//   tiny   d 32, ff 64, 1 cross + 2 spatial-temporal, 2 heads, 16-d latents, 8 tokens: for tests
// Unknown keys are errors (a misspelt key must not silently fall back to a default).
//
// Conventions (both MeanFlow papers): z_t = (1 - t) z_0 + t eps, t = 1 is noise, t = 0 data,
// the path velocity v = eps - z_0, r <= t the other end of the averaging interval.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::nn {

struct DenoiserConfig {
  std::string profile = "paper";
  // --- shapes
  int latent_dim = 128;  // per-part latent (the RVQ code_dim)
  int parts = 3;         // upper, hands, lower, in this order
  int tokens = 32;       // latent steps per window (128 frames / 4)
  int seed_tokens = 4;   // history tokens h (the seed condition; excluded from the loss)
  // --- network
  int d_model = 256;
  int ff = 1024;           // MLP width of the spatial-temporal blocks (cross blocks: ff * parts)
  int heads = 4;
  int cross_layers = 3;
  int st_layers = 8;
  double drop_path = 0.1;  // stochastic depth rate of every residual branch
  double dropout = 0.0;    // inside attention and MLPs
  // --- condition
  // The audio input: "frames" = one [amplitude, onset] row per motion frame (sh/audio/features.h
  // frame_features) through a dilated convolution stack; "wav" = the paper's 16 kHz amplitude
  // envelope and onset indicator (sample_features: kSamplesPerFrame samples per motion frame)
  // through a strided convolution stack of GestureLSM's WavEncoder form.
  std::string audio_input = "frames";
  int audio_channels = 2;    // [amplitude, onset]
  int frames_per_token = 4;  // audio comes per motion frame (tokens * 4), pooled to the token rate
  int audio_width = 128;     // channels of the convolutional audio encoder (its last blocks)
  int num_emotions = 8;      // index -1 = unknown: a learned "unknown" embedding
  int num_speakers = 31;
  // --- the paper's ablations
  bool temporal_attention = true;
  bool spatial_attention = true;
  bool affect_condition = true;   // false: no emotion embedding (the paper's "w/o affective condition")
  bool speaker_condition = true;  // false: no speaker embedding
  // --- deviations from the paper (Eq. 4 is plain softmax(QK^T/sqrt(d))V on the raw condition),
  // off in the paper profile: RoPE on the cross-attention's queries and keys over the shared
  // time axis (the condition has no other position signal), and a LayerNorm on the condition.
  bool cross_rope = true;
  bool cond_norm = true;
  // --- objective: imf | meanflow | shortcut | flow
  std::string objective = "imf";
  // (t, r) sampling. "uniform": a, b ~ U(0,1), t = max, r = max(min, t - delta_max) (the
  // paper's iMF); "logit_normal": both sigmoid(N(p_mean, p_std)) (original MeanFlow);
  // "auto": uniform for imf and flow, logit_normal for meanflow (shortcut always uses
  // GestureLSM's Beta(2, 1.2) on the data-ness 1 - t).
  std::string time_sampler = "auto";
  double delta_max = 1.0;    // cap on t - r
  double fm_fraction = 0.5;  // share of each batch with r = t (imf; iMF's data_proportion)
  double meanflow_fm_fraction = 0.75;  // the same for the original MeanFlow
  double p_mean = -0.4, p_std = 1.0;
  // Guidance (imf): omega = exp(u log(1 + omega_max)), u ~ U(0,1); t_min ~ U(t_min_range),
  // t_max ~ U(t_max_range); the effective scale is omega inside [t_min, t_max], 1 outside.
  // Flow-matching samples (r = t) get the interval [0, 1].
  double omega_max = 1.0;
  std::array<double, 2> t_min_range = {0.0, 0.5};
  std::array<double, 2> t_max_range = {0.5, 1.0};
  double meanflow_omega = 1.0;  // original MeanFlow's fixed CFG scale in the target (1 = none)
  double cond_dropout = 0.1;    // share of samples trained with the null condition
  // Label dropout: the share of samples whose emotion (speaker) is replaced by the "unknown"
  // row, each drawn on its own, so that row is trained and generation without a label uses a
  // learned embedding (the paper's "unknown label embeddings"; supp.: dropout rates 0.1).
  double emotion_dropout = 0.1;
  double speaker_dropout = 0.1;
  // Losses: per sample L = mean over non-seed elements of the squared error; weighted
  // L / sg((L + adaptive_eps)^adaptive_p) (adaptive_p 0 = plain MSE).
  double adaptive_p = 1.0;
  double adaptive_eps = 0.01;
  double lambda_u = 1.0, lambda_v = 1.0;
  // imf: weight of a loss on the token-to-token differences of V and v against the target's
  // (the velocity terms of EMAGE-style losses, here on the latent stream): it weighs the
  // error's high-frequency part, which decodes to jitter. 0 = the paper's loss.
  double lambda_delta = 0.0;
  // iMF's JVP tangent: "model" = the net's own v head at h = 0 (iMF), "target" = the guided
  // target v* (the paper's equation as written).
  std::string jvp_tangent = "model";
  // Shortcut (GestureLSM): share of the batch trained for self-consistency, with steps
  // 2d = 2^-k, k in 0 .. shortcut_levels - 1 (two steps of d as the target).
  double shortcut_fraction = 0.25;
  int shortcut_levels = 7;

  int cond_dim() const { return parts * d_model; }
  // Values per motion frame of Condition::audio: audio_channels, or audio_channels x
  // kSamplesPerFrame for "wav" (row layout of sample_features).
  int audio_row() const;
  int frames() const { return tokens * frames_per_token; }
  // time_sampler with "auto" resolved for this objective.
  std::string resolved_time_sampler() const;
};

// The names accepted by denoiser_profile.
std::vector<std::string> denoiser_profiles();
// The full default config of a profile, as JSON. std::invalid_argument for an unknown name.
nlohmann::json denoiser_profile(const std::string& name);
// defaults of the file's profile (or `profile` if the file names none), then the file, then
// "key=value" overrides. An empty path means no file.
nlohmann::json resolve_denoiser_config(const std::string& file, const std::vector<std::string>& overrides,
                                       const std::string& profile = "paper");
// Validates and converts. sh::Error("<where>: ...") names the key for unknown keys, wrong
// types and values out of range.
DenoiserConfig parse_denoiser_config(const nlohmann::json& config, const std::string& where);
nlohmann::json to_json(const DenoiserConfig& config);

}  // namespace sh::nn
