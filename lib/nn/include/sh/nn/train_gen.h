// Training the speech-to-motion generator on a BEAT2-layout folder with a frozen RVQ-VAE
// (torch-free interface).
//
// Config (JSON or YAML): {"profile": NAME, "model": {denoiser_config.h keys}, "train": {...},
// "data": {...}}. The profile (paper, cpu, tiny) picks the denoiser profile of that name and
// the train defaults below; the file and "section.key=value" overrides then apply.
// model.latent_dim, parts and frames_per_token come from the tokenizer (a file that sets them
// differently is refused).
//
// A run folder holds, as train-rvq's (train.h): config.json, checkpoint.pt (format
// "socialhumanoid-gen": "denoiser.<name>" weights, "ema.<name>" when train.ema_decay > 0,
// "optim.denoiser.<name>.*" AdamW state, "rng.cpu" and "rng.flow" generator states,
// "audio.mean"/"audio.std" the train-split audio feature scaling), rvq.pt (a copy of the
// tokenizer the run was trained with, so a run folder generates on its own), scalars.csv,
// report.json. The same command on an existing run resumes; the losses from there equal those
// of an uninterrupted run. `init` starts a new run from another run's weights (fine-tuning,
// e.g. BEAT2 to AffectMoCap with data.balance_emotions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::nn {

struct GenTrainConfig {
  int stride_tokens = 5;  // 20 motion frames, the paper's clip stride
  int batch_size = 64;
  double lr = 1e-4;
  double beta1 = 0.9, beta2 = 0.95, eps = 1e-8, weight_decay = 0.0;
  int warmup_steps = 1000;
  int64_t max_steps = 100000;
  std::vector<int64_t> milestones;
  double gamma = 0.1;
  double grad_clip = 1.0;   // global norm; 0 = off
  double ema_decay = 0.0;   // > 0: keep an EMA of the weights; generation uses it
  int64_t checkpoint_every = 1000;
  int64_t log_every = 10;
  uint64_t seed = 0;
  int threads = 2;
  int workers = 2;  // data loading threads (tokenising clips, audio features)
  std::string device = "cpu";
};

struct GenDataConfig {
  std::vector<std::string> splits = {"train"};
  std::vector<int> speakers;
  bool balance_emotions = false;
  // The generator's latents are the tokenizer's encoder output / latent_scale (s_vq). 0 keeps
  // the tokenizer's own; another value (a new run only) is written into the run's copy of the
  // tokenizer, which decodes with it: the weights are the same, the scale is a post factor.
  double latent_scale = 0.0;
};

struct GenConfig {
  std::string profile = "paper";
  nlohmann::json model;  // denoiser config (parse_denoiser_config)
  GenTrainConfig train;
  GenDataConfig data;
};

std::vector<std::string> gen_profiles();
nlohmann::json gen_profile(const std::string& name);  // std::invalid_argument for an unknown one
nlohmann::json resolve_gen_config(const std::string& file, const std::vector<std::string>& overrides,
                                  const std::string& profile = "paper");
GenConfig parse_gen_config(const nlohmann::json& config, const std::string& where);
nlohmann::json to_json(const GenConfig& config);

struct TrainGenOptions {
  std::filesystem::path data;  // BEAT2-layout folder with wave16k/
  std::filesystem::path rvq;   // a train-rvq run folder or its checkpoint.pt
  std::filesystem::path out;
  std::filesystem::path init;  // optional: a train-gen run (or checkpoint) to start from
  nlohmann::json config;       // resolved (resolve_gen_config)
  bool show_progress = true;
  std::function<void(int64_t step, const std::map<std::string, double>& scalars)> on_step;
};

struct TrainGenResult {
  int64_t start_step = 0, end_step = 0;
  bool resumed = false;
  double seconds = 0, windows_per_s = 0;
  int64_t windows = 0;
  std::vector<std::map<std::string, double>> steps;
  nlohmann::json report;
};

TrainGenResult train_gen(const TrainGenOptions& options);

// A run folder for generation only: checkpoint.pt with the weights generation uses (the EMA
// when the run kept one) and the audio scaling, rvq.pt with the tokenizer's weights and
// normalisation; no optimiser state or random generators (a quarter of the size; it cannot be
// resumed). sh::Error naming the file for a bad run. Written atomically.
void export_gen_run(const std::filesystem::path& run, const std::filesystem::path& out);

}  // namespace sh::nn
