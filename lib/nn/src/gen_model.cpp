#include "sh/nn/gen_model.h"

#include "sh/core/error.h"
#include "sh/nn/train_gen.h"

namespace sh::nn {
namespace fs = std::filesystem;

AudioNorm audio_norm_from(const Checkpoint& c, const fs::path& path) {
  const auto m = c.tensors.find("audio.mean"), s = c.tensors.find("audio.std");
  if (m == c.tensors.end() || s == c.tensors.end() || m->second.numel() != s->second.numel()) {
    throw Error(path.string(), "no audio feature scaling (audio.mean / audio.std): not a train-gen checkpoint");
  }
  AudioNorm n;
  const torch::Tensor mf = m->second.to(torch::kFloat32).contiguous(), sf = s->second.to(torch::kFloat32).contiguous();
  n.mean.assign(mf.data_ptr<float>(), mf.data_ptr<float>() + mf.numel());
  n.std.assign(sf.data_ptr<float>(), sf.data_ptr<float>() + sf.numel());
  return n;
}

GenModel load_gen_model(const fs::path& run, const std::string& device) {
  GenModel g;
  g.checkpoint = fs::is_directory(run) ? run / "checkpoint.pt" : run;
  g.tokenizer = g.checkpoint.parent_path() / "rvq.pt";
  if (!fs::exists(g.checkpoint)) throw Error(g.checkpoint.string(), "no such file (a train-gen run folder?)");
  const Checkpoint c = load_checkpoint(g.checkpoint, kGenCheckpointFormat);
  g.meta = c.meta;
  g.step = c.meta.value("step", int64_t(0));
  if (!c.meta.contains("config")) throw Error(g.checkpoint.string(), "no config in the checkpoint's meta");
  const GenConfig cfg = parse_gen_config(c.meta["config"], g.checkpoint.string());
  g.config = parse_denoiser_config(cfg.model, g.checkpoint.string() + ": model");
  g.audio_norm = audio_norm_from(c, g.checkpoint);
  if (static_cast<int>(g.audio_norm.mean.size()) != g.config.audio_row()) {
    throw Error(g.checkpoint.string(), "audio scaling has " + std::to_string(g.audio_norm.mean.size()) +
                                           " values per frame, the model " + std::to_string(g.config.audio_row()));
  }
  g.net = Denoiser(g.config);
  g.ema = c.meta.value("has_ema", false);
  load_module_state(*g.net, c, g.ema ? "ema." : "denoiser.", g.checkpoint);
  g.net->to(torch::Device(device));
  g.net->eval();
  return g;
}

}  // namespace sh::nn
