// Checkpoints: one file, a plain dict written by torch::pickle_save, which Python reads with
// torch.load(path) and writes with torch.save(dict(...)) (plain dicts only: an OrderedDict
// state_dict must be wrapped in dict(), ../shared/reference/stack-feasibility.md 1.4).
//
//   "__meta__"   JSON text: {"format": "socialhumanoid-rvq", "version": 1, "step", "config",
//                "parts": {"upper": 78, ...}, ...}
//   "<part>.<name>"             model parameters and buffers (PyTorch state_dict names, e.g.
//                               "upper.encoder.net.0.weight", "upper.rvq.stages.0.codebook")
//   "optim.<part>.<name>.exp_avg", ".exp_avg_sq", ".step"   torch::optim::AdamW state
//   "stats.mean", "stats.std"   333-d normalisation of the train split (float64)
//   "rng.cpu"                   the torch CPU generator state (uint8)
// Includes torch/torch.h.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

namespace sh::nn {

inline constexpr const char* kCheckpointFormat = "socialhumanoid-rvq";
inline constexpr int kCheckpointVersion = 1;

struct Checkpoint {
  nlohmann::json meta;
  std::map<std::string, torch::Tensor> tensors;  // on the CPU
};

// Atomic (temporary file, then rename): an interrupted save never leaves a half checkpoint.
void save_checkpoint(const std::filesystem::path& path, const Checkpoint& checkpoint);
// sh::Error naming the file for a missing, truncated or foreign file, or a wrong format.
// `format` is the meta's "format" the caller expects (the FGD extractor's is "socialhumanoid-fgd").
Checkpoint load_checkpoint(const std::filesystem::path& path, const std::string& format = kCheckpointFormat);

// Copies checkpoint tensors "<prefix><name>" into the module's parameters and buffers.
// sh::Error naming the file for a missing tensor, a shape that differs (a checkpoint of
// another model size) or a tensor under the prefix that the module does not have.
void load_module_state(torch::nn::Module& module, const Checkpoint& checkpoint, const std::string& prefix,
                       const std::filesystem::path& path);
// The module's tensors under "<prefix><name>", copied to the CPU.
void add_module_state(const torch::nn::Module& module, const std::string& prefix, Checkpoint* checkpoint);

std::string shape_string(const torch::Tensor& t);  // "(2, 3)"

}  // namespace sh::nn
