// The pieces every training run shares (the RVQ-VAE's, the generator's): learning-rate
// schedule, AdamW and RNG state in and out of a checkpoint, the resume check, scalars.csv.
// What makes a resumed run equal an uninterrupted one lives here once. Includes torch/torch.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "sh/nn/checkpoint.h"

namespace sh::nn {

// Linear warm-up from 0 over `warmup` steps, then base * gamma^(milestones passed).
double scheduled_lr(double base, int64_t step, int64_t warmup, const std::vector<int64_t>& milestones, double gamma);
void set_lr(torch::optim::Optimizer& optim, double lr);  // every group (AdamW options)

// The default CPU generator's state (uint8), and back.
torch::Tensor cpu_rng_state();
void set_cpu_rng_state(const torch::Tensor& state);

// AdamW moments and per-parameter step as "<prefix><param>.exp_avg|exp_avg_sq|step"; a
// parameter that never had a gradient has no state and no tensors.
void add_adamw_state(const torch::optim::AdamW& optim, const torch::nn::Module& module, const std::string& prefix,
                     Checkpoint* checkpoint);
// sh::Error naming `path` for incomplete state or a shape that differs from the parameter.
void load_adamw_state(torch::optim::AdamW& optim, const torch::nn::Module& module, const std::string& prefix,
                      const Checkpoint& checkpoint, const std::filesystem::path& path, const torch::Device& device);

// Resuming with another model, data or schedule would silently train something else: every key
// of `sections` in the saved config must equal the new one, except train.<key> for the keys in
// `changeable` (how long and how it runs). sh::Error naming `where` and the key.
void require_same_run(const nlohmann::json& saved, const nlohmann::json& now, const std::vector<std::string>& sections,
                      const std::vector<std::string>& changeable, const std::filesystem::path& where);
// max_steps, threads, workers, prefetch, device, checkpoint_every, log_every.
const std::vector<std::string>& run_keys();

// scalars.csv: a header of `columns`, then one row per logged step. Opening for a run that
// starts at `start_step` keeps only the rows up to it: rows logged after the checkpoint belong
// to a run that did not survive. A missing key is written as nan.
class ScalarLog {
 public:
  ScalarLog(const std::filesystem::path& path, std::vector<std::string> columns, int64_t start_step);
  void append(const std::map<std::string, double>& scalars);
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::ofstream out_;
};

}  // namespace sh::nn
