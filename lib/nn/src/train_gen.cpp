// The generator's training loop: a frozen tokenizer's latents and the speech features of each
// window, the objective of flow.h, AdamW, an optional weight EMA, checkpoints that resume
// exactly (run_state.h).
#include "sh/nn/train_gen.h"

#include <chrono>
#include <cstdio>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/datasets/clips.h"
#include "sh/io/config.h"
#include "sh/motion/clip.h"
#include "sh/nn/checkpoint.h"
#include "sh/nn/denoiser.h"
#include "sh/nn/flow.h"
#include "sh/nn/gen_data.h"
#include "sh/nn/gen_model.h"
#include "sh/nn/run_state.h"
#include "sh/nn/tokenizer.h"

namespace sh::nn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A fine-tune may add emotions (AffectMoCap's enthusiasm after BEAT2's eight): the init model's
// rows are kept, its unknown row moves to the end, and each new emotion starts as a copy of it,
// so the model's first answer to a new label is its unconditioned one. Returns the init model's
// emotion count when the table grew, else 0 (a larger table is left for load_module_state to
// refuse with its shape message).
int grow_emotion_table(Checkpoint* c, const std::string& prefix, int num_emotions) {
  const auto it = c->tensors.find(prefix + "emotion.weight");
  if (it == c->tensors.end()) return 0;
  const torch::Tensor old = it->second;
  const int64_t rows = old.size(0);
  if (old.dim() != 2 || rows < 1 || rows >= num_emotions + 1) return 0;
  torch::Tensor grown = torch::empty({num_emotions + 1, old.size(1)}, old.options());
  grown.slice(0, 0, rows - 1).copy_(old.slice(0, 0, rows - 1));
  grown.slice(0, rows - 1, num_emotions + 1).copy_(old[rows - 1].unsqueeze(0).expand({num_emotions + 2 - rows, old.size(1)}));
  it->second = grown;
  return static_cast<int>(rows - 1);
}

fs::path checkpoint_in(const fs::path& p) { return fs::is_directory(p) ? p / "checkpoint.pt" : p; }

torch::Tensor generator_state(at::Generator& gen) {
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void set_generator_state(at::Generator& gen, const torch::Tensor& state) {
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(state);
}

// Copies `a` to `b` atomically (a half-copied tokenizer must never pass for one).
void copy_atomic(const fs::path& a, const fs::path& b) { write_file_atomic(b, read_file(a)); }

TrainGenResult train_gen_impl(const TrainGenOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out = options.out;
  const fs::path ckpt_path = out / "checkpoint.pt", rvq_path = out / "rvq.pt";
  GenConfig cfg = parse_gen_config(options.config, "config");
  const GenTrainConfig& t = cfg.train;
  const torch::Device device(t.device);
  if (device.is_cuda() && !torch::cuda::is_available()) {
    throw Error("train.device", "CUDA is not available in this libtorch build (Debian's libtorch is CPU-only; "
                                "build against a CUDA LibTorch, see docs/training.md)");
  }
  torch::set_num_threads(t.threads);

  TrainGenResult result;
  Checkpoint resume;
  const bool resuming = fs::exists(ckpt_path);
  if (resuming) {
    resume = load_checkpoint(ckpt_path, kGenCheckpointFormat);
    result.resumed = true;
    result.start_step = resume.meta.at("step").get<int64_t>();
    if (!fs::exists(rvq_path)) throw Error(rvq_path.string(), "missing: the run's tokenizer copy is gone");
  } else {
    if (options.rvq.empty()) throw Error("--rvq", "a new run needs the tokenizer (a train-rvq run)");
    const fs::path src = checkpoint_in(options.rvq);
    RvqTokenizer::load(src);  // refuse a bad tokenizer before anything is written
    fs::create_directories(out);
    if (cfg.data.latent_scale > 0) {
      Checkpoint rvq = load_checkpoint(src);
      rvq.meta["config"]["model"]["latent_scale"] = cfg.data.latent_scale;
      save_checkpoint(rvq_path, rvq);
    } else {
      copy_atomic(src, rvq_path);
    }
  }
  const RvqTokenizer tokenizer = RvqTokenizer::load(rvq_path, t.device);
  if (tokenizer.parts().size() != 3) {
    throw Error(rvq_path.string(), "the generator needs a tokenizer with all three parts (upper, hands, lower)");
  }
  // The latent shape is the tokenizer's; a config that says otherwise is a mistake.
  for (const auto& [key, value] : std::vector<std::pair<std::string, int>>{
           {"latent_dim", tokenizer.config().model.code_dim},
           {"parts", 3},
           {"frames_per_token", tokenizer.config().model.downsample()}}) {
    const json given = options.config.contains("model") ? options.config["model"].value(key, json()) : json();
    const json profile_value = gen_profile(cfg.profile)["model"][key];
    if (!given.is_null() && given != profile_value && given.get<int>() != value) {
      throw Error("config", "model." + key + " = " + given.dump() + " but the tokenizer " + rvq_path.string() +
                                " has " + std::to_string(value));
    }
    cfg.model[key] = value;
  }
  const DenoiserConfig dc = parse_denoiser_config(cfg.model, "config: model");
  const json resolved = to_json(cfg);
  if (resuming) require_same_run(resume.meta.at("config"), resolved, {"model", "train", "data"}, run_keys(), ckpt_path);
  fs::create_directories(out);
  io::write_json(out / "config.json", resolved);

  GenDataOptions data_options;
  data_options.splits = cfg.data.splits;
  data_options.speakers = cfg.data.speakers;
  data_options.threads = t.workers;
  data_options.audio_input = dc.audio_input;
  const GenDataset set = load_gen_dataset(options.data, tokenizer, data_options);
  for (const auto& clip : set.clips) {
    if (clip.emotion >= dc.num_emotions) {
      throw Error(options.data.string(), "clip " + clip.id + " has emotion '" + motion::emotion_name(clip.emotion) +
                                             "' (label " + std::to_string(clip.emotion) + ") but the model has " +
                                             std::to_string(dc.num_emotions) + " emotions: set model.num_emotions=" +
                                             std::to_string(clip.emotion + 1));
    }
  }
  // A fine-tune keeps the audio scaling its weights were trained with: statistics of a small
  // affect corpus (one fitted capture, say) would feed the network features it never saw.
  AudioNorm norm;
  Checkpoint init_checkpoint;
  const fs::path init_path = options.init.empty() || resuming ? fs::path() : checkpoint_in(options.init);
  if (!init_path.empty()) init_checkpoint = load_checkpoint(init_path, kGenCheckpointFormat);
  if (resuming) {
    norm = audio_norm_from(resume, ckpt_path);
  } else if (!init_path.empty()) {
    norm = audio_norm_from(init_checkpoint, init_path);
  } else {
    norm = compute_audio_norm(set, dc.audio_input == "wav" ? dc.audio_channels : 0);
  }
  if (static_cast<int>(norm.mean.size()) != dc.audio_row()) {
    const std::string from = resuming ? ckpt_path.string() : !init_path.empty() ? init_path.string() : options.data.string();
    throw Error(from, "its audio scaling has " + std::to_string(norm.mean.size()) + " values per frame, the model (audio_input " +
                          dc.audio_input + ") expects " + std::to_string(dc.audio_row()));
  }
  const std::vector<GenWindow> windows = make_gen_windows(set, dc.tokens, t.stride_tokens);
  if (windows.empty()) {
    throw Error(options.data.string(), "no clip is at least " + std::to_string(dc.frames()) + " frames long");
  }
  result.windows = static_cast<int64_t>(windows.size());
  std::vector<int> window_emotions;
  for (const auto& w : windows) window_emotions.push_back(set.clips[static_cast<size_t>(w.clip)].emotion);
  const datasets::WindowSampler sampler(window_emotions, {t.seed, true, cfg.data.balance_emotions});

  if (!resuming) torch::manual_seed(t.seed);
  Denoiser net(dc);
  int init_emotions = 0;  // > 0: the init model knew this many emotions, fewer than the config
  if (resuming) {
    load_module_state(*net, resume, "denoiser.", ckpt_path);
  } else if (!init_path.empty()) {
    const std::string prefix = init_checkpoint.meta.value("has_ema", false) ? "ema." : "denoiser.";
    init_emotions = grow_emotion_table(&init_checkpoint, prefix, dc.num_emotions);
    load_module_state(*net, init_checkpoint, prefix, init_path);
    init_checkpoint = Checkpoint();
  }
  net->to(device);
  net->train();
  Denoiser ema{nullptr};
  if (t.ema_decay > 0) {
    ema = Denoiser(dc);
    if (resuming) {
      load_module_state(*ema, resume, "ema.", ckpt_path);
    } else {
      torch::NoGradGuard no_grad;
      const auto src = net->named_parameters(true);
      for (auto& p : ema->named_parameters(true)) p.value().copy_(src[p.key()]);
      const auto srcb = net->named_buffers(true);
      for (auto& b : ema->named_buffers(true)) b.value().copy_(srcb[b.key()]);
    }
    ema->to(device);
    ema->eval();
  }
  torch::optim::AdamW optim(net->parameters(true), torch::optim::AdamWOptions(t.lr)
                                                       .betas(std::make_tuple(t.beta1, t.beta2))
                                                       .eps(t.eps)
                                                       .weight_decay(t.weight_decay));
  at::Generator gen = make_generator(t.seed);
  double elapsed_before = 0;
  if (resuming) {
    load_adamw_state(optim, *net, "optim.denoiser.", resume, ckpt_path, device);
    set_cpu_rng_state(resume.tensors.at("rng.cpu"));
    set_generator_state(gen, resume.tensors.at("rng.flow"));
    elapsed_before = resume.meta.value("elapsed_s", 0.0);
  }
  resume = Checkpoint();

  ScalarLog csv(out / "scalars.csv",
                {"step", "lr", "loss", "mse_u", "mse_v", "mse_fm", "mse_sc", "mse_delta", "grad_norm", "windows_per_s", "elapsed_s"},
                result.start_step);
  auto save = [&](int64_t step, double elapsed) {
    Checkpoint c;
    c.meta = {{"format", kGenCheckpointFormat}, {"version", 1},      {"step", step},
              {"config", resolved},             {"elapsed_s", elapsed}, {"data", options.data.string()},
              {"windows", result.windows},      {"rvq", "rvq.pt"},     {"has_ema", bool(ema)}};
    add_module_state(*net, "denoiser.", &c);
    if (ema) add_module_state(*ema, "ema.", &c);
    add_adamw_state(optim, *net, "optim.denoiser.", &c);
    c.tensors["rng.cpu"] = cpu_rng_state();
    c.tensors["rng.flow"] = generator_state(gen);
    c.tensors["audio.mean"] = torch::tensor(norm.mean);
    c.tensors["audio.std"] = torch::tensor(norm.std);
    save_checkpoint(ckpt_path, c);
  };

  const int P = dc.parts, T = dc.tokens, D = dc.latent_dim, F = dc.frames(), C = dc.audio_row();
  const int64_t todo = std::max<int64_t>(0, t.max_steps - result.start_step);
  std::unique_ptr<Progress> progress;
  if (options.show_progress && todo > 0) {
    progress = std::make_unique<Progress>(
        result.resumed ? "train-gen (from step " + std::to_string(result.start_step) + ")" : "train-gen", todo);
  }
  std::map<std::string, double> last;
  int64_t step = result.start_step;
  const auto loop_start = std::chrono::steady_clock::now();
  std::vector<float> x0(size_t(t.batch_size) * P * T * D), audio(size_t(t.batch_size) * F * C);
  std::vector<int64_t> emotion(t.batch_size), speaker(t.batch_size);
  while (step < t.max_steps) {
    // Batch `step` of the stream: a function of (seed, step) only, so a resumed run sees the
    // same windows an uninterrupted one would.
    const std::vector<int> idx = sampler.batch(step, t.batch_size);
    for (int b = 0; b < t.batch_size; ++b) {
      const GenWindow& w = windows[static_cast<size_t>(idx[static_cast<size_t>(b)])];
      const GenClip& clip = set.clips[static_cast<size_t>(w.clip)];
      for (int p = 0; p < P; ++p) {
        for (int k = 0; k < T; ++k) {
          const float* src = clip.latents.row(w.start + k).data() + p * D;
          std::copy(src, src + D, x0.data() + ((size_t(b) * P + p) * T + k) * D);
        }
      }
      for (int f = 0; f < F; ++f) {
        for (int ch = 0; ch < C; ++ch) {
          audio[(size_t(b) * F + f) * C + ch] = (clip.audio(w.start * dc.frames_per_token + f, ch) - norm.mean[ch]) / norm.std[ch];
        }
      }
      emotion[b] = clip.emotion;
      speaker[b] = clip.speaker;
    }
    ++step;
    FlowBatch batch;
    batch.x0 = torch::from_blob(x0.data(), {t.batch_size, P, T, D}, torch::kFloat32).to(device);
    batch.cond.audio = torch::from_blob(audio.data(), {t.batch_size, F, C}, torch::kFloat32).to(device);
    batch.cond.emotion = torch::from_blob(emotion.data(), {t.batch_size}, torch::kInt64).to(device);
    batch.cond.speaker = torch::from_blob(speaker.data(), {t.batch_size}, torch::kInt64).to(device);
    if (device.is_cpu()) {  // from_blob views the reused buffers: copy before the next batch
      batch.x0 = batch.x0.clone();
      batch.cond.audio = batch.cond.audio.clone();
      batch.cond.emotion = batch.cond.emotion.clone();
      batch.cond.speaker = batch.cond.speaker.clone();
    }
    const double lr = scheduled_lr(t.lr, step, t.warmup_steps, t.milestones, t.gamma);
    set_lr(optim, lr);
    optim.zero_grad();
    const LossResult r = flow_loss(net, dc, batch, gen);
    r.loss.backward();
    double grad_norm = 0;
    if (t.grad_clip > 0) {
      grad_norm = torch::nn::utils::clip_grad_norm_(net->parameters(true), t.grad_clip);
    }
    optim.step();
    if (ema) {
      torch::NoGradGuard no_grad;
      const auto src = net->named_parameters(true);
      for (auto& p : ema->named_parameters(true)) p.value().mul_(t.ema_decay).add_(src[p.key()], 1.0 - t.ema_decay);
    }
    const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
    std::map<std::string, double> s = r.scalars;
    s["step"] = double(step);
    s["lr"] = lr;
    s["loss"] = r.loss.item<double>();
    s["grad_norm"] = grad_norm;
    s["windows_per_s"] = double(step - result.start_step) * t.batch_size / std::max(1e-9, loop_s);
    s["elapsed_s"] = elapsed_before + loop_s;
    if (step % t.log_every == 0 || step == t.max_steps) csv.append(s);
    result.steps.push_back(s);
    last = s;
    if (options.on_step) options.on_step(step, s);
    if (step % t.checkpoint_every == 0 || step == t.max_steps) save(step, s["elapsed_s"]);
    if (progress) {
      char status[128];
      std::snprintf(status, sizeof status, "loss %.4f  %.1f win/s", s["loss"], s["windows_per_s"]);
      progress->update(step - result.start_step, status);
    }
  }
  if (todo == 0 && !fs::exists(ckpt_path)) save(step, 0.0);
  if (progress) progress->finish();
  result.end_step = step;
  const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.windows_per_s = step > result.start_step ? double(step - result.start_step) * t.batch_size / loop_s : 0.0;

  Report report("train-gen");
  report.inputs()["data"] = options.data.string();
  report.inputs()["rvq"] = options.rvq.string();
  if (!options.init.empty()) report.inputs()["init"] = options.init.string();
  if (init_emotions > 0) {
    report.inputs()["init_emotions"] = init_emotions;  // the init model's; the new ones start unconditioned
  }
  report.config() = resolved;
  report.outputs()["run"] = out.string();
  report.outputs()["checkpoint"] = ckpt_path.string();
  report.outputs()["tokenizer"] = rvq_path.string();
  report.metrics()["start_step"] = result.start_step;
  report.metrics()["end_step"] = result.end_step;
  report.metrics()["resumed"] = result.resumed;
  report.metrics()["windows"] = result.windows;
  report.metrics()["train_clips"] = set.clips.size();
  report.metrics()["parameters"] = count_parameters(*net);
  report.metrics()["windows_per_s"] = result.windows_per_s;
  report.metrics()["last_step"] = last;
  report.add_timing("total", result.seconds);
  report.add_timing("train_loop", loop_s);
  for (const auto& w : set.warnings) report.add_warning(w);
  report.doc()["machine"] = machine_summary();
  report.write(out / "report.json");
  result.report = report.doc();
  return result;
}

}  // namespace

void export_gen_run(const fs::path& run, const fs::path& out) {
  const fs::path ckpt = checkpoint_in(run), rvq = ckpt.parent_path() / "rvq.pt";
  const Checkpoint g = load_checkpoint(ckpt, kGenCheckpointFormat);
  const Checkpoint r = load_checkpoint(rvq);
  const bool ema = g.meta.value("has_ema", false);
  auto keep = [](const Checkpoint& c, const std::vector<std::string>& prefixes) {
    Checkpoint k;
    k.meta = c.meta;
    k.meta["exported"] = true;
    for (const auto& [name, t] : c.tensors) {
      for (const auto& p : prefixes) {
        if (name.rfind(p, 0) == 0) k.tensors[name] = t;
      }
    }
    return k;
  };
  // Generation loads "ema." when has_ema, else "denoiser.": keep only that set.
  const Checkpoint gen = keep(g, {ema ? "ema." : "denoiser.", "audio."});
  std::vector<std::string> parts;
  for (const auto& [name, dims] : r.meta.value("parts", json::object()).items()) parts.push_back(name + ".");
  parts.push_back("stats.");
  const Checkpoint tok = keep(r, parts);
  fs::create_directories(out);
  save_checkpoint(out / "rvq.pt", tok);
  save_checkpoint(out / "checkpoint.pt", gen);
}

TrainGenResult train_gen(const TrainGenOptions& options) {
  try {
    return train_gen_impl(options);
  } catch (const c10::Error& e) {
    throw std::runtime_error(std::string("libtorch: ") + e.what_without_backtrace());
  }
}

}  // namespace sh::nn
