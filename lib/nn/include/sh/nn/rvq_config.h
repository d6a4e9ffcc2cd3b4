// Configuration of the part-wise RVQ-VAE and its training (torch-free).
//
// A config is JSON (read from YAML or JSON by sh::io::read_config) with three sections:
//   {"profile": "paper", "model": {...}, "train": {...}, "data": {...}}
// "profile" picks the defaults the file's values then override:
//   paper  GestureLSM's sizes (width 512, 6 x 1024 x 128 codebooks, batch 256, 300k steps;
//          ../shared/reference/generator-and-benchmark.md 1.5)
//   cpu    width 128, 6 x 512 x 128 codebooks, batch 64: trains in hours on 2 cores, and keeps
//          the 128-d latent the generator expects
//   tiny   width 32, 6 x 32 x 16 codebooks, batch 16, 16-frame windows, 1 thread: seconds,
//          for tests
// Unknown keys are errors (a misspelt key must not silently fall back to a default).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sh::nn {

struct RvqModelConfig {
  int width = 512;           // conv channels
  int code_dim = 128;        // latent / code size
  int down_t = 2;            // stride-2 stages: 2 -> 4x temporal downsampling
  int depth = 3;             // residual blocks per stage
  int dilation_growth = 3;   // dilations growth^(depth-1) ... 1 (9, 3, 1)
  double res_dropout = 0.2;  // inside each residual block
  int num_quantizers = 6;
  int codebook_size = 1024;
  double quantizer_dropout = 0.2;  // probability that a forward uses only stages 0..k, k ~ U{0..5}
  double gumbel_tau = 0.5;         // training code choice: argmax(-dist / tau + Gumbel); 0 = argmin
  double ema_decay = 0.99;
  double dead_code_threshold = 1.0;  // EMA count below which a code is reset to a batch vector
  double commit_weight = 0.02;
  double latent_scale = 5.0;  // s_vq: the generator sees encoder output / s_vq
  int downsample() const { return 1 << down_t; }
};

struct RvqTrainConfig {
  std::vector<std::string> parts = {"upper", "hands", "lower"};
  int window = 64;
  int stride = 20;
  int batch_size = 256;
  double lr = 2e-4;
  double beta1 = 0.9, beta2 = 0.99, eps = 1e-8, weight_decay = 0.0;
  int warmup_steps = 400;  // linear warm-up from 0
  int64_t max_steps = 300000;
  std::vector<int64_t> milestones = {200000};  // lr *= gamma at each
  double gamma = 0.05;
  int64_t checkpoint_every = 1000;
  int64_t log_every = 1;  // rows of scalars.csv
  uint64_t seed = 0;
  int threads = 2;   // torch intra-op threads
  int workers = 2;   // batch-assembly threads
  int prefetch = 4;  // batches built ahead
  std::string device = "cpu";
};

struct RvqDataConfig {
  std::vector<std::string> splits = {"train"};
  std::vector<int> speakers;  // empty = all
  bool balance_emotions = false;
};

struct RvqConfig {
  std::string profile = "paper";
  RvqModelConfig model;
  RvqTrainConfig train;
  RvqDataConfig data;
};

// The names accepted by rvq_profile.
std::vector<std::string> rvq_profiles();
// The full default config of a profile, as JSON. std::invalid_argument for an unknown name.
nlohmann::json rvq_profile(const std::string& name);
// defaults of the file's profile (or `profile` if the file names none), then the file, then
// "key.sub=value" overrides. An empty path means no file.
nlohmann::json resolve_rvq_config(const std::string& file, const std::vector<std::string>& overrides,
                                  const std::string& profile = "paper");
// Validates and converts. sh::Error("<where>: ...") names the key for unknown keys, wrong
// types and values out of range.
RvqConfig parse_rvq_config(const nlohmann::json& config, const std::string& where);
nlohmann::json to_json(const RvqConfig& config);

}  // namespace sh::nn
