#include "sh/nn/rvq_config.h"

#include <stdexcept>

#include "config_fields.h"
#include "sh/core/error.h"
#include "sh/io/config.h"
#include "sh/motion/parts.h"

namespace sh::nn {
namespace {
using nlohmann::json;
using config::reject_unknown;
using config::require;
using config::take;

RvqConfig profile_config(const std::string& name) {
  RvqConfig c;
  c.profile = name;
  if (name == "paper") return c;
  if (name == "cpu") {
    c.model.width = 128;
    c.model.codebook_size = 512;
    c.train.batch_size = 64;
    c.train.lr = 5e-4;
    c.train.warmup_steps = 200;
    c.train.max_steps = 20000;
    c.train.milestones = {15000};
    c.train.gamma = 0.1;
    c.train.checkpoint_every = 500;
    return c;
  }
  if (name == "tiny") {
    c.model.width = 32;
    c.model.code_dim = 16;
    c.model.depth = 2;
    // 16 windows x 4 tokens = 64 vectors per step for 32 codes: the dead-code threshold of 1
    // (a code must win about once per batch) then only resets codes that really starve.
    c.model.codebook_size = 32;
    c.train.window = 16;
    c.train.stride = 8;
    c.train.batch_size = 16;
    c.train.lr = 2e-3;
    c.train.threads = 1;
    c.train.warmup_steps = 10;
    c.train.max_steps = 200;
    c.train.milestones = {};
    c.train.checkpoint_every = 50;
    c.train.workers = 1;
    c.train.prefetch = 2;
    return c;
  }
  throw std::invalid_argument("unknown RVQ profile '" + name + "' (paper, cpu, tiny)");
}

}  // namespace

std::vector<std::string> rvq_profiles() { return {"paper", "cpu", "tiny"}; }

json rvq_profile(const std::string& name) { return to_json(profile_config(name)); }

json to_json(const RvqConfig& c) {
  const auto& m = c.model;
  const auto& t = c.train;
  return json{
      {"profile", c.profile},
      {"model",
       {{"width", m.width}, {"code_dim", m.code_dim}, {"down_t", m.down_t}, {"depth", m.depth},
        {"dilation_growth", m.dilation_growth}, {"res_dropout", m.res_dropout},
        {"num_quantizers", m.num_quantizers}, {"codebook_size", m.codebook_size},
        {"quantizer_dropout", m.quantizer_dropout}, {"gumbel_tau", m.gumbel_tau}, {"ema_decay", m.ema_decay},
        {"dead_code_threshold", m.dead_code_threshold}, {"commit_weight", m.commit_weight},
        {"latent_scale", m.latent_scale}}},
      {"train",
       {{"parts", t.parts}, {"window", t.window}, {"stride", t.stride}, {"batch_size", t.batch_size},
        {"lr", t.lr}, {"beta1", t.beta1}, {"beta2", t.beta2}, {"eps", t.eps}, {"weight_decay", t.weight_decay},
        {"warmup_steps", t.warmup_steps}, {"max_steps", t.max_steps}, {"milestones", t.milestones},
        {"gamma", t.gamma}, {"checkpoint_every", t.checkpoint_every}, {"log_every", t.log_every},
        {"seed", t.seed}, {"threads", t.threads}, {"workers", t.workers}, {"prefetch", t.prefetch},
        {"device", t.device}}},
      {"data",
       {{"splits", c.data.splits}, {"speakers", c.data.speakers}, {"balance_emotions", c.data.balance_emotions}}}};
}

json resolve_rvq_config(const std::string& file, const std::vector<std::string>& overrides,
                        const std::string& profile) {
  return config::resolve_with_profile(file, overrides, profile, rvq_profile);
}

RvqConfig parse_rvq_config(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where, "the config must be a mapping");
  std::string name = "paper";
  take(j, "profile", &name, where, "");
  RvqConfig c;
  try {
    c = profile_config(name);
  } catch (const std::invalid_argument& e) {
    throw Error(where, e.what());
  }
  const json known = to_json(c);
  reject_unknown(j, known, where, "");
  const json model = j.value("model", json::object());
  const json train = j.value("train", json::object());
  const json data = j.value("data", json::object());
  reject_unknown(model, known["model"], where, "model.");
  reject_unknown(train, known["train"], where, "train.");
  reject_unknown(data, known["data"], where, "data.");
  auto& m = c.model;
  const std::string mp = "model.", tp = "train.", dp = "data.";
  take(model, "width", &m.width, where, mp);
  take(model, "code_dim", &m.code_dim, where, mp);
  take(model, "down_t", &m.down_t, where, mp);
  take(model, "depth", &m.depth, where, mp);
  take(model, "dilation_growth", &m.dilation_growth, where, mp);
  take(model, "res_dropout", &m.res_dropout, where, mp);
  take(model, "num_quantizers", &m.num_quantizers, where, mp);
  take(model, "codebook_size", &m.codebook_size, where, mp);
  take(model, "quantizer_dropout", &m.quantizer_dropout, where, mp);
  take(model, "gumbel_tau", &m.gumbel_tau, where, mp);
  take(model, "ema_decay", &m.ema_decay, where, mp);
  take(model, "dead_code_threshold", &m.dead_code_threshold, where, mp);
  take(model, "commit_weight", &m.commit_weight, where, mp);
  take(model, "latent_scale", &m.latent_scale, where, mp);
  auto& t = c.train;
  take(train, "parts", &t.parts, where, tp);
  take(train, "window", &t.window, where, tp);
  take(train, "stride", &t.stride, where, tp);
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
  take(train, "checkpoint_every", &t.checkpoint_every, where, tp);
  take(train, "log_every", &t.log_every, where, tp);
  take(train, "seed", &t.seed, where, tp);
  take(train, "threads", &t.threads, where, tp);
  take(train, "workers", &t.workers, where, tp);
  take(train, "prefetch", &t.prefetch, where, tp);
  take(train, "device", &t.device, where, tp);
  take(data, "splits", &c.data.splits, where, dp);
  take(data, "speakers", &c.data.speakers, where, dp);
  take(data, "balance_emotions", &c.data.balance_emotions, where, dp);

  require(m.width >= 1 && m.code_dim >= 1 && m.depth >= 1 && m.dilation_growth >= 1, where,
          "model.width, code_dim, depth and dilation_growth must be >= 1");
  require(m.down_t >= 0 && m.down_t <= 6, where, "model.down_t must be in 0..6");
  require(m.num_quantizers >= 1 && m.codebook_size >= 2, where,
          "model.num_quantizers must be >= 1 and model.codebook_size >= 2");
  require(m.res_dropout >= 0 && m.res_dropout < 1 && m.quantizer_dropout >= 0 && m.quantizer_dropout <= 1,
          where, "model.res_dropout must be in [0, 1) and model.quantizer_dropout in [0, 1]");
  require(m.ema_decay > 0 && m.ema_decay < 1, where, "model.ema_decay must be in (0, 1)");
  require(m.gumbel_tau >= 0 && m.latent_scale > 0 && m.commit_weight >= 0, where,
          "model.gumbel_tau and commit_weight must be >= 0, latent_scale > 0");
  require(!t.parts.empty(), where, "train.parts must name at least one part");
  for (const auto& p : t.parts) {
    try {
      motion::part_from_name(p);
    } catch (const std::invalid_argument&) {
      throw Error(where, "train.parts: unknown part '" + p + "' (upper, hands, lower)");
    }
  }
  require(t.window >= 1 && t.window % m.downsample() == 0, where,
          "train.window must be a positive multiple of " + std::to_string(m.downsample()));
  require(t.stride >= 1 && t.batch_size >= 1, where, "train.stride and batch_size must be >= 1");
  require(t.lr > 0 && t.gamma > 0 && t.eps > 0 && t.weight_decay >= 0, where,
          "train.lr, gamma and eps must be > 0, weight_decay >= 0");
  require(t.beta1 >= 0 && t.beta1 < 1 && t.beta2 >= 0 && t.beta2 < 1, where, "train.beta1/beta2 must be in [0, 1)");
  require(t.warmup_steps >= 0 && t.max_steps >= 0, where, "train.warmup_steps and max_steps must be >= 0");
  require(t.checkpoint_every >= 1 && t.log_every >= 1, where, "train.checkpoint_every and log_every must be >= 1");
  require(t.threads >= 1 && t.workers >= 1 && t.prefetch >= 1, where,
          "train.threads, workers and prefetch must be >= 1");
  require(t.device == "cpu" || t.device == "cuda" || t.device.rfind("cuda:", 0) == 0, where,
          "train.device must be cpu, cuda or cuda:N");
  require(!c.data.splits.empty(), where, "data.splits must name at least one split");
  return c;
}

}  // namespace sh::nn
