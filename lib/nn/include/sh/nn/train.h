// Training the part-wise RVQ-VAEs on a BEAT2-layout folder (torch-free interface).
//
// A run folder holds:
//   config.json     the resolved config (written at the start)
//   checkpoint.pt   model, optimiser, RNG state, step, normalisation (see checkpoint.h);
//                   written atomically every train.checkpoint_every steps and at the end
//   stats.npz       the train-split normalisation (also inside the checkpoint)
//   scalars.csv     one row per train.log_every steps: step, lr, loss, per part loss/recon/
//                   commit/perplexity (mean over active stages)/resets, windows_per_s, elapsed_s
//   report.json     written at the end of each invocation
// Running again on a folder with a checkpoint resumes: step, weights, AdamW moments, the torch
// CPU generator and the data order (a function of seed and step) come back, rows of
// scalars.csv after the checkpoint are dropped, and the losses from there equal those of an
// uninterrupted run (same thread count, CPU). The config may then differ from the run's only
// in train.max_steps, threads, workers, prefetch, device, checkpoint_every and log_every.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::nn {

struct TrainRvqOptions {
  std::filesystem::path data;  // BEAT2-layout folder
  std::filesystem::path out;   // run folder
  nlohmann::json config;       // resolved (resolve_rvq_config)
  bool show_progress = true;
  // After every step, with its scalars; may throw (the tests simulate a crash this way).
  std::function<void(int64_t step, const std::map<std::string, double>& scalars)> on_step;
};

struct TrainRvqResult {
  int64_t start_step = 0;  // the step the run started from (0, or the checkpoint's)
  int64_t end_step = 0;
  bool resumed = false;
  double seconds = 0;
  double windows_per_s = 0;
  int64_t windows = 0;  // in the dataset
  std::vector<std::map<std::string, double>> steps;  // scalars of each step run here
  nlohmann::json report;
};

TrainRvqResult train_rvq(const TrainRvqOptions& options);

// The scalars' column order in scalars.csv for a list of parts.
std::vector<std::string> scalar_columns(const std::vector<std::string>& parts);

}  // namespace sh::nn
