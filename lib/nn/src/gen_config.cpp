// The generator run's config: the denoiser's (denoiser_config.h) under "model", the training
// schedule and data choice here.
#include <stdexcept>

#include "config_fields.h"
#include "sh/core/error.h"
#include "sh/io/config.h"
#include "sh/nn/denoiser_config.h"
#include "sh/nn/train_gen.h"

namespace sh::nn {
namespace {
using nlohmann::json;
using config::reject_unknown;
using config::require;
using config::take;

GenConfig profile_config(const std::string& name) {
  GenConfig c;
  c.profile = name;
  c.model = denoiser_profile(name);  // std::invalid_argument for an unknown name
  if (name == "paper") return c;     // the paper's batch 64
  if (name == "cpu") {
    c.train.batch_size = 32;
    c.train.lr = 5e-4;
    c.train.warmup_steps = 200;
    c.train.max_steps = 6000;
    c.train.checkpoint_every = 500;
    c.train.ema_decay = 0.999;
    return c;
  }
  if (name == "tiny") {
    c.train.stride_tokens = 2;
    c.train.batch_size = 8;
    c.train.lr = 2e-3;
    c.train.warmup_steps = 5;
    c.train.max_steps = 40;
    c.train.checkpoint_every = 20;
    c.train.log_every = 1;
    c.train.threads = 1;
    c.train.workers = 1;
    return c;
  }
  throw std::invalid_argument("unknown generator profile '" + name + "' (paper, cpu, tiny)");
}

}  // namespace

std::vector<std::string> gen_profiles() { return {"paper", "cpu", "tiny"}; }

json gen_profile(const std::string& name) { return to_json(profile_config(name)); }

json resolve_gen_config(const std::string& file, const std::vector<std::string>& overrides, const std::string& profile) {
  return config::resolve_with_profile(file, overrides, profile, gen_profile);
}

json to_json(const GenConfig& c) {
  const auto& t = c.train;
  return json{{"profile", c.profile},
              {"model", c.model},
              {"train",
               {{"stride_tokens", t.stride_tokens}, {"batch_size", t.batch_size}, {"lr", t.lr}, {"beta1", t.beta1},
                {"beta2", t.beta2}, {"eps", t.eps}, {"weight_decay", t.weight_decay},
                {"warmup_steps", t.warmup_steps}, {"max_steps", t.max_steps}, {"milestones", t.milestones},
                {"gamma", t.gamma}, {"grad_clip", t.grad_clip}, {"ema_decay", t.ema_decay},
                {"checkpoint_every", t.checkpoint_every}, {"log_every", t.log_every}, {"seed", t.seed},
                {"threads", t.threads}, {"workers", t.workers}, {"device", t.device}}},
              {"data",
               {{"splits", c.data.splits}, {"speakers", c.data.speakers},
                {"balance_emotions", c.data.balance_emotions}, {"latent_scale", c.data.latent_scale}}}};
}

GenConfig parse_gen_config(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where, "the config must be a mapping");
  std::string name = "paper";
  take(j, "profile", &name, where, "");
  GenConfig c;
  try {
    c = profile_config(name);
  } catch (const std::invalid_argument& e) {
    throw Error(where, e.what());
  }
  const json known = to_json(c);
  reject_unknown(j, known, where, "");
  const json train = j.value("train", json::object());
  const json data = j.value("data", json::object());
  reject_unknown(train, known["train"], where, "train.");
  reject_unknown(data, known["data"], where, "data.");
  // The model section is the denoiser's own config; its parser names bad keys.
  json model = c.model;
  if (j.contains("model")) {
    if (!j["model"].is_object()) throw Error(where, "'model' must be a mapping");
    for (auto it = j["model"].begin(); it != j["model"].end(); ++it) model[it.key()] = it.value();
  }
  c.model = to_json(parse_denoiser_config(model, where + ": model"));
  auto& t = c.train;
  const std::string tp = "train.", dp = "data.";
  take(train, "stride_tokens", &t.stride_tokens, where, tp);
  take(train, "batch_size", &t.batch_size, where, tp);
  take(train, "lr", &t.lr, where, tp);
  take(train, "beta1", &t.beta1, where, tp);
  take(train, "beta2", &t.beta2, where, tp);
  take(train, "eps", &t.eps, where, tp);
  take(train, "weight_decay", &t.weight_decay, where, tp);
  take(train, "warmup_steps", &t.warmup_steps, where, tp);
  take(train, "max_steps", &t.max_steps, where, tp);
  take(train, "milestones", &t.milestones, where, tp);
  take(train, "gamma", &t.gamma, where, tp);
  take(train, "grad_clip", &t.grad_clip, where, tp);
  take(train, "ema_decay", &t.ema_decay, where, tp);
  take(train, "checkpoint_every", &t.checkpoint_every, where, tp);
  take(train, "log_every", &t.log_every, where, tp);
  take(train, "seed", &t.seed, where, tp);
  take(train, "threads", &t.threads, where, tp);
  take(train, "workers", &t.workers, where, tp);
  take(train, "device", &t.device, where, tp);
  take(data, "splits", &c.data.splits, where, dp);
  take(data, "speakers", &c.data.speakers, where, dp);
  take(data, "balance_emotions", &c.data.balance_emotions, where, dp);
  take(data, "latent_scale", &c.data.latent_scale, where, dp);
  require(t.stride_tokens >= 1 && t.batch_size >= 1, where, "train.stride_tokens and batch_size must be >= 1");
  require(t.lr > 0 && t.gamma > 0 && t.eps > 0 && t.weight_decay >= 0 && t.grad_clip >= 0, where,
          "train.lr, gamma and eps must be > 0, weight_decay and grad_clip >= 0");
  require(t.beta1 >= 0 && t.beta1 < 1 && t.beta2 >= 0 && t.beta2 < 1, where, "train.beta1/beta2 must be in [0, 1)");
  require(t.ema_decay >= 0 && t.ema_decay < 1, where, "train.ema_decay must be in [0, 1)");
  require(t.warmup_steps >= 0 && t.max_steps >= 0, where, "train.warmup_steps and max_steps must be >= 0");
  require(t.checkpoint_every >= 1 && t.log_every >= 1, where, "train.checkpoint_every and log_every must be >= 1");
  require(t.threads >= 1 && t.workers >= 1, where, "train.threads and workers must be >= 1");
  require(t.device == "cpu" || t.device == "cuda" || t.device.rfind("cuda:", 0) == 0, where,
          "train.device must be cpu, cuda or cuda:N");
  require(!c.data.splits.empty(), where, "data.splits must name at least one split");
  require(c.data.latent_scale >= 0, where, "data.latent_scale must be >= 0 (0: the tokenizer's own)");
  return c;
}

}  // namespace sh::nn
