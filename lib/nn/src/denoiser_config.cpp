#include "sh/nn/denoiser_config.h"

#include <stdexcept>

#include "config_fields.h"
#include "sh/audio/features.h"
#include "sh/core/error.h"
#include "sh/io/config.h"

namespace sh::nn {
namespace {
using config::reject_unknown;
using config::require;
using config::take;
using nlohmann::json;

DenoiserConfig profile_config(const std::string& name) {
  DenoiserConfig c;
  c.profile = name;
  if (name == "paper") {
    c.cross_rope = false;  // paper-literal: Eq. 4 as written
    c.cond_norm = false;
    return c;
  }
  if (name == "cpu") {
    c.d_model = 128;
    c.ff = 512;
    c.cross_layers = 2;
    c.st_layers = 4;
    c.audio_width = 64;
    return c;
  }
  if (name == "tiny") {
    c.latent_dim = 16;  // the tiny RVQ profile's code_dim
    c.tokens = 8;       // 32-frame windows
    c.seed_tokens = 2;
    c.d_model = 32;
    c.ff = 64;
    c.heads = 2;
    c.cross_layers = 1;
    c.st_layers = 2;
    c.audio_width = 16;
    return c;
  }
  throw std::invalid_argument("unknown denoiser profile '" + name + "' (paper, cpu, tiny)");
}

bool in(double x, double lo, double hi) { return x >= lo && x <= hi; }

}  // namespace

std::string DenoiserConfig::resolved_time_sampler() const {
  if (time_sampler != "auto") return time_sampler;
  return objective == "meanflow" ? "logit_normal" : "uniform";
}

int DenoiserConfig::audio_row() const {
  return audio_input == "wav" ? audio_channels * audio::kSamplesPerFrame : audio_channels;
}

std::vector<std::string> denoiser_profiles() { return {"paper", "cpu", "tiny"}; }

json denoiser_profile(const std::string& name) { return to_json(profile_config(name)); }

json to_json(const DenoiserConfig& c) {
  return json{{"profile", c.profile},
              {"latent_dim", c.latent_dim},
              {"parts", c.parts},
              {"tokens", c.tokens},
              {"seed_tokens", c.seed_tokens},
              {"d_model", c.d_model},
              {"ff", c.ff},
              {"heads", c.heads},
              {"cross_layers", c.cross_layers},
              {"st_layers", c.st_layers},
              {"drop_path", c.drop_path},
              {"dropout", c.dropout},
              {"audio_input", c.audio_input},
              {"audio_channels", c.audio_channels},
              {"frames_per_token", c.frames_per_token},
              {"audio_width", c.audio_width},
              {"num_emotions", c.num_emotions},
              {"num_speakers", c.num_speakers},
              {"temporal_attention", c.temporal_attention},
              {"spatial_attention", c.spatial_attention},
              {"affect_condition", c.affect_condition},
              {"speaker_condition", c.speaker_condition},
              {"cross_rope", c.cross_rope},
              {"cond_norm", c.cond_norm},
              {"objective", c.objective},
              {"time_sampler", c.time_sampler},
              {"delta_max", c.delta_max},
              {"fm_fraction", c.fm_fraction},
              {"meanflow_fm_fraction", c.meanflow_fm_fraction},
              {"p_mean", c.p_mean},
              {"p_std", c.p_std},
              {"omega_max", c.omega_max},
              {"t_min_range", c.t_min_range},
              {"t_max_range", c.t_max_range},
              {"meanflow_omega", c.meanflow_omega},
              {"cond_dropout", c.cond_dropout},
              {"emotion_dropout", c.emotion_dropout},
              {"speaker_dropout", c.speaker_dropout},
              {"adaptive_p", c.adaptive_p},
              {"adaptive_eps", c.adaptive_eps},
              {"lambda_u", c.lambda_u},
              {"lambda_v", c.lambda_v},
              {"lambda_delta", c.lambda_delta},
              {"jvp_tangent", c.jvp_tangent},
              {"shortcut_fraction", c.shortcut_fraction},
              {"shortcut_levels", c.shortcut_levels}};
}

json resolve_denoiser_config(const std::string& file, const std::vector<std::string>& overrides,
                             const std::string& profile) {
  return config::resolve_with_profile(file, overrides, profile, denoiser_profile);
}

DenoiserConfig parse_denoiser_config(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where, "the denoiser config must be a mapping");
  std::string name = "paper";
  take(j, "profile", &name, where);
  DenoiserConfig c;
  try {
    c = profile_config(name);
  } catch (const std::invalid_argument& e) {
    throw Error(where, e.what());
  }
  const json known = to_json(c);
  reject_unknown(j, known, where, "");
  take(j, "latent_dim", &c.latent_dim, where);
  take(j, "parts", &c.parts, where);
  take(j, "tokens", &c.tokens, where);
  take(j, "seed_tokens", &c.seed_tokens, where);
  take(j, "d_model", &c.d_model, where);
  take(j, "ff", &c.ff, where);
  take(j, "heads", &c.heads, where);
  take(j, "cross_layers", &c.cross_layers, where);
  take(j, "st_layers", &c.st_layers, where);
  take(j, "drop_path", &c.drop_path, where);
  take(j, "dropout", &c.dropout, where);
  take(j, "audio_input", &c.audio_input, where);
  take(j, "audio_channels", &c.audio_channels, where);
  take(j, "frames_per_token", &c.frames_per_token, where);
  take(j, "audio_width", &c.audio_width, where);
  take(j, "num_emotions", &c.num_emotions, where);
  take(j, "num_speakers", &c.num_speakers, where);
  take(j, "temporal_attention", &c.temporal_attention, where);
  take(j, "spatial_attention", &c.spatial_attention, where);
  take(j, "affect_condition", &c.affect_condition, where);
  take(j, "speaker_condition", &c.speaker_condition, where);
  take(j, "cross_rope", &c.cross_rope, where);
  take(j, "cond_norm", &c.cond_norm, where);
  take(j, "objective", &c.objective, where);
  take(j, "time_sampler", &c.time_sampler, where);
  take(j, "delta_max", &c.delta_max, where);
  take(j, "fm_fraction", &c.fm_fraction, where);
  take(j, "meanflow_fm_fraction", &c.meanflow_fm_fraction, where);
  take(j, "p_mean", &c.p_mean, where);
  take(j, "p_std", &c.p_std, where);
  take(j, "omega_max", &c.omega_max, where);
  take(j, "t_min_range", &c.t_min_range, where);
  take(j, "t_max_range", &c.t_max_range, where);
  take(j, "meanflow_omega", &c.meanflow_omega, where);
  take(j, "cond_dropout", &c.cond_dropout, where);
  take(j, "emotion_dropout", &c.emotion_dropout, where);
  take(j, "speaker_dropout", &c.speaker_dropout, where);
  take(j, "adaptive_p", &c.adaptive_p, where);
  take(j, "adaptive_eps", &c.adaptive_eps, where);
  take(j, "lambda_u", &c.lambda_u, where);
  take(j, "lambda_v", &c.lambda_v, where);
  take(j, "lambda_delta", &c.lambda_delta, where);
  take(j, "jvp_tangent", &c.jvp_tangent, where);
  take(j, "shortcut_fraction", &c.shortcut_fraction, where);
  take(j, "shortcut_levels", &c.shortcut_levels, where);

  require(c.latent_dim >= 1 && c.parts >= 1 && c.tokens >= 1, where, "latent_dim, parts and tokens must be >= 1");
  require(c.seed_tokens >= 0 && c.seed_tokens < c.tokens, where, "seed_tokens must be in 0 .. tokens - 1");
  require(c.d_model >= 2 && c.ff >= 1 && c.heads >= 1, where, "d_model must be >= 2, ff and heads >= 1");
  require(c.d_model % c.heads == 0 && (c.d_model / c.heads) % 2 == 0, where,
          "d_model must be a multiple of 2 * heads (RoPE needs an even head width)");
  require(c.cross_layers >= 0 && c.st_layers >= 0, where, "cross_layers and st_layers must be >= 0");
  require(c.drop_path >= 0 && c.drop_path < 1 && c.dropout >= 0 && c.dropout < 1, where,
          "drop_path and dropout must be in [0, 1)");
  require(c.audio_channels >= 1 && c.frames_per_token >= 1 && c.audio_width >= 1, where,
          "audio_channels, frames_per_token and audio_width must be >= 1");
  require(c.audio_input == "frames" || c.audio_input == "wav", where,
          "audio_input must be frames or wav, not '" + c.audio_input + "'");
  require(c.audio_input != "wav" || (c.audio_channels == 2 && c.audio_width >= 8), where,
          "audio_input wav takes audio_channels 2 (amplitude, onset) and audio_width >= 8");
  require(c.num_emotions >= 1 && c.num_speakers >= 1, where, "num_emotions and num_speakers must be >= 1");
  require(c.objective == "imf" || c.objective == "meanflow" || c.objective == "shortcut" || c.objective == "flow",
          where, "objective must be imf, meanflow, shortcut or flow, not '" + c.objective + "'");
  require(c.time_sampler == "auto" || c.time_sampler == "uniform" || c.time_sampler == "logit_normal", where,
          "time_sampler must be auto, uniform or logit_normal, not '" + c.time_sampler + "'");
  require(c.delta_max > 0 && c.delta_max <= 1, where, "delta_max must be in (0, 1]");
  require(in(c.fm_fraction, 0, 1) && in(c.meanflow_fm_fraction, 0, 1), where,
          "fm_fraction and meanflow_fm_fraction must be in [0, 1]");
  require(c.p_std > 0, where, "p_std must be > 0");
  require(c.omega_max >= 0 && c.meanflow_omega >= 0, where, "omega_max and meanflow_omega must be >= 0");
  require(in(c.t_min_range[0], 0, 1) && in(c.t_min_range[1], c.t_min_range[0], 1), where,
          "t_min_range must be [lo, hi] with 0 <= lo <= hi <= 1");
  require(in(c.t_max_range[0], 0, 1) && in(c.t_max_range[1], c.t_max_range[0], 1), where,
          "t_max_range must be [lo, hi] with 0 <= lo <= hi <= 1");
  require(in(c.cond_dropout, 0, 1), where, "cond_dropout must be in [0, 1]");
  require(in(c.emotion_dropout, 0, 1) && in(c.speaker_dropout, 0, 1), where,
          "emotion_dropout and speaker_dropout must be in [0, 1]");
  require(c.adaptive_p >= 0 && c.adaptive_eps > 0, where, "adaptive_p must be >= 0 and adaptive_eps > 0");
  require(c.lambda_u >= 0 && c.lambda_v >= 0 && c.lambda_delta >= 0, where,
          "lambda_u, lambda_v and lambda_delta must be >= 0");
  require(c.lambda_delta == 0 || c.objective == "imf", where,
          "lambda_delta is a term of the imf loss only (objective " + c.objective + ")");
  require(c.jvp_tangent == "model" || c.jvp_tangent == "target", where,
          "jvp_tangent must be model or target, not '" + c.jvp_tangent + "'");
  require(in(c.shortcut_fraction, 0, 1), where, "shortcut_fraction must be in [0, 1]");
  require(c.shortcut_levels >= 1 && c.shortcut_levels <= 16, where, "shortcut_levels must be in 1 .. 16");
  return c;
}

}  // namespace sh::nn
