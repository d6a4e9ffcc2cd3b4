// A trained generator as train-gen saved it: the denoiser (its EMA weights when the run kept
// them), its config and the train-split audio feature scaling. Includes torch/torch.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "sh/nn/checkpoint.h"
#include "sh/nn/denoiser.h"
#include "sh/nn/gen_data.h"

namespace sh::nn {

inline constexpr const char* kGenCheckpointFormat = "socialhumanoid-gen";

// "audio.mean" / "audio.std" of a generator checkpoint. sh::Error naming `path` if absent.
AudioNorm audio_norm_from(const Checkpoint& checkpoint, const std::filesystem::path& path);

struct GenModel {
  DenoiserConfig config;
  Denoiser net{nullptr};  // eval mode
  AudioNorm audio_norm;
  nlohmann::json meta;
  int64_t step = 0;
  std::filesystem::path checkpoint, tokenizer;  // the run's checkpoint.pt and rvq.pt
  bool ema = false;  // the weights are the run's EMA
};

// `run` is a train-gen run folder or its checkpoint.pt (the tokenizer is the rvq.pt beside
// it). sh::Error naming the file for a missing, corrupt or mismatched checkpoint.
GenModel load_gen_model(const std::filesystem::path& run, const std::string& device = "cpu");

}  // namespace sh::nn
