#include "sh/nn/train.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/core/progress.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/datasets/clips.h"
#include "sh/io/config.h"
#include "sh/io/norm_stats.h"
#include "sh/nn/checkpoint.h"
#include "sh/nn/rvq.h"
#include "sh/nn/rvq_config.h"
#include "sh/nn/run_state.h"

namespace sh::nn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct PartState {
  motion::Part part;
  std::string name;
  RvqVae model{nullptr};
  std::unique_ptr<torch::optim::AdamW> optim;
  torch::Tensor columns;
};

}  // namespace

std::vector<std::string> scalar_columns(const std::vector<std::string>& parts) {
  std::vector<std::string> c = {"step", "lr", "loss"};
  for (const auto& p : parts) {
    for (const char* k : {"_loss", "_recon", "_commit", "_perplexity", "_resets", "_active"}) c.push_back(p + k);
  }
  c.push_back("windows_per_s");
  c.push_back("elapsed_s");
  return c;
}

namespace {
TrainRvqResult train_rvq_impl(const TrainRvqOptions& options);
}  // namespace

TrainRvqResult train_rvq(const TrainRvqOptions& options) {
  try {
    return train_rvq_impl(options);
  } catch (const c10::Error& e) {
    // libtorch's messages carry a stack trace of ~20 frames: keep the message.
    throw std::runtime_error(std::string("libtorch: ") + e.what_without_backtrace());
  }
}

namespace {
TrainRvqResult train_rvq_impl(const TrainRvqOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out = options.out;
  const fs::path ckpt_path = out / "checkpoint.pt", config_path = out / "config.json";
  const fs::path csv_path = out / "scalars.csv";
  const RvqConfig cfg = parse_rvq_config(options.config, "config");
  const RvqTrainConfig& t = cfg.train;
  const json resolved = to_json(cfg);

  const torch::Device device(t.device);
  if (device.is_cuda() && !torch::cuda::is_available()) {
    throw Error("train.device", "CUDA is not available in this libtorch build (Debian's libtorch is CPU-only; "
                                "build against a CUDA LibTorch, see docs/training.md)");
  }
  torch::set_num_threads(t.threads);

  TrainRvqResult result;
  Checkpoint resume;
  if (fs::exists(ckpt_path)) {
    resume = load_checkpoint(ckpt_path);
    require_same_run(resume.meta.at("config"), resolved, {"model", "train", "data"}, run_keys(), ckpt_path);
    result.resumed = true;
    result.start_step = resume.meta.at("step").get<int64_t>();
  }
  fs::create_directories(out);
  io::write_json(config_path, resolved);

  // Data: the selected splits, normalised with the train statistics the run started with.
  datasets::ClipSetOptions data_options;
  data_options.splits = cfg.data.splits;
  data_options.speakers = cfg.data.speakers;
  data_options.threads = t.workers;
  const datasets::ClipSet set = datasets::load_clip_set(options.data, data_options);
  motion::NormStats stats;
  if (result.resumed) {
    const auto mean = resume.tensors.at("stats.mean").to(torch::kFloat64).contiguous();
    const auto sd = resume.tensors.at("stats.std").to(torch::kFloat64).contiguous();
    stats.mean = Eigen::Map<const Eigen::VectorXd>(mean.data_ptr<double>(), mean.numel());
    stats.std = Eigen::Map<const Eigen::VectorXd>(sd.data_ptr<double>(), sd.numel());
  } else {
    stats = datasets::compute_clip_stats(set);
  }
  io::save_norm_stats(out / "stats.npz", stats);
  const std::vector<datasets::Window> windows = datasets::make_windows(set, t.window, t.stride);
  if (windows.empty()) {
    throw Error(options.data.string(), "no clip is at least " + std::to_string(t.window) + " frames long");
  }
  result.windows = static_cast<int64_t>(windows.size());
  std::vector<int> window_emotions;
  for (const auto& w : windows) window_emotions.push_back(set.clips[w.clip].emotion);
  const datasets::WindowSampler sampler(window_emotions, {t.seed, true, cfg.data.balance_emotions});

  // Models and optimiser state.
  if (!result.resumed) torch::manual_seed(t.seed);
  std::vector<PartState> parts;
  for (const auto& name : t.parts) {
    PartState p;
    p.part = motion::part_from_name(name);
    p.name = name;
    p.model = make_part_model(p.part, cfg.model);
    if (result.resumed) load_module_state(*p.model, resume, name + ".", ckpt_path);
    p.model->to(device);
    p.model->train();
    // torch.optim.AdamW (decoupled weight decay, bias-corrected moments); its state goes into
    // the checkpoint as named tensors "optim.<part>.<param>.exp_avg|exp_avg_sq|step".
    p.optim = std::make_unique<torch::optim::AdamW>(
        p.model->parameters(true), torch::optim::AdamWOptions(t.lr)
                                       .betas(std::make_tuple(t.beta1, t.beta2))
                                       .eps(t.eps)
                                       .weight_decay(t.weight_decay));
    if (result.resumed) load_adamw_state(*p.optim, *p.model, "optim." + name + ".", resume, ckpt_path, device);
    const std::vector<int>& cols = motion::part_columns(p.part);
    p.columns = torch::tensor(std::vector<int64_t>(cols.begin(), cols.end()), torch::kLong).to(device);
    parts.push_back(std::move(p));
  }
  double elapsed_before = 0;
  if (result.resumed) {
    set_cpu_rng_state(resume.tensors.at("rng.cpu"));
    if (device.is_cuda()) torch::cuda::manual_seed_all(t.seed + static_cast<uint64_t>(result.start_step));
    elapsed_before = resume.meta.value("elapsed_s", 0.0);
  }
  resume = Checkpoint();  // free the copy

  ScalarLog csv(csv_path, scalar_columns(t.parts), result.start_step);

  auto save = [&](int64_t step, double elapsed) {
    Checkpoint c;
    json part_dims = json::object();
    for (const auto& p : parts) part_dims[p.name] = motion::part_dims(p.part);
    c.meta = {{"format", kCheckpointFormat}, {"version", kCheckpointVersion}, {"step", step},
              {"config", resolved},          {"parts", part_dims},            {"elapsed_s", elapsed},
              {"data", options.data.string()}, {"windows", result.windows},   {"train_frames", set.total_frames()}};
    for (const auto& p : parts) {
      add_module_state(*p.model, p.name + ".", &c);
      add_adamw_state(*p.optim, *p.model, "optim." + p.name + ".", &c);
    }
    c.tensors["stats.mean"] = torch::from_blob(const_cast<double*>(stats.mean.data()), {stats.dims()}, torch::kFloat64).clone();
    c.tensors["stats.std"] = torch::from_blob(const_cast<double*>(stats.std.data()), {stats.dims()}, torch::kFloat64).clone();
    c.tensors["rng.cpu"] = cpu_rng_state();
    save_checkpoint(ckpt_path, c);
  };

  datasets::BatchLoader::Options lo;
  lo.batch_size = t.batch_size;
  lo.length = t.window;
  lo.workers = t.workers;
  lo.prefetch = t.prefetch;
  lo.first_batch = result.start_step;
  const int64_t todo = std::max<int64_t>(0, t.max_steps - result.start_step);
  std::unique_ptr<Progress> progress;
  if (options.show_progress && todo > 0) {
    progress = std::make_unique<Progress>(
        result.resumed ? "train-rvq (from step " + std::to_string(result.start_step) + ")" : "train-rvq", todo);
  }
  std::map<std::string, double> last;
  int64_t step = result.start_step;
  const auto loop_start = std::chrono::steady_clock::now();
  if (todo > 0) {
    datasets::BatchLoader loader(set, windows, sampler, &stats, lo);
    while (step < t.max_steps) {
      const datasets::WindowBatch batch = loader.next();
      ++step;
      const double lr = scheduled_lr(t.lr, step, t.warmup_steps, t.milestones, t.gamma);
      const torch::Tensor x =
          torch::from_blob(const_cast<float*>(batch.data.data()), {batch.size, batch.length, batch.dims}, torch::kFloat32)
              .to(device);
      std::map<std::string, double> s;
      double total = 0;
      for (auto& p : parts) {
        const torch::Tensor xp = x.index_select(2, p.columns);
        const VaeResult r = p.model->forward(xp);
        r.loss.backward();
        set_lr(*p.optim, lr);
        p.optim->step();
        // Undefined, not zero: a parameter with no gradient next step (a dropped quantizer
        // stage) is then skipped by AdamW, as torch.optim skips grad None.
        for (auto& param : p.model->parameters(true)) param.mutable_grad() = torch::Tensor();
        const double loss = r.loss.item<double>();
        total += loss;
        double perp = 0;
        for (double v : r.rvq.perplexity) perp += v;
        s[p.name + "_loss"] = loss;
        s[p.name + "_recon"] = r.recon_loss.item<double>();
        s[p.name + "_commit"] = r.commit.item<double>();
        s[p.name + "_perplexity"] = perp / std::max<size_t>(1, r.rvq.perplexity.size());
        s[p.name + "_resets"] = double(r.rvq.resets);
        s[p.name + "_active"] = r.rvq.active;
      }
      const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
      s["step"] = double(step);
      s["lr"] = lr;
      s["loss"] = total;
      s["windows_per_s"] = double(step - result.start_step) * t.batch_size / std::max(1e-9, loop_s);
      s["elapsed_s"] = elapsed_before + loop_s;
      if (step % t.log_every == 0 || step == t.max_steps) {
        csv.append(s);
      }
      result.steps.push_back(s);
      last = s;
      if (options.on_step) options.on_step(step, s);
      if (step % t.checkpoint_every == 0 || step == t.max_steps) save(step, s["elapsed_s"]);
      if (progress) {
        char status[128];
        std::snprintf(status, sizeof status, "loss %.4f  %.1f win/s", total, s["windows_per_s"]);
        progress->update(step - result.start_step, status);
      }
    }
  } else if (!fs::exists(ckpt_path)) {
    save(step, 0.0);  // max_steps 0: an initialised model
  }
  if (progress) progress->finish();
  result.end_step = step;
  const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.windows_per_s = step > result.start_step ? double(step - result.start_step) * t.batch_size / loop_s : 0.0;

  Report report("train-rvq");
  report.inputs()["data"] = options.data.string();
  report.config() = resolved;
  report.outputs()["run"] = out.string();
  report.outputs()["checkpoint"] = ckpt_path.string();
  report.outputs()["scalars"] = csv_path.string();
  report.outputs()["config"] = config_path.string();
  report.metrics()["start_step"] = result.start_step;
  report.metrics()["end_step"] = result.end_step;
  report.metrics()["resumed"] = result.resumed;
  report.metrics()["windows"] = result.windows;
  report.metrics()["train_clips"] = set.clips.size();
  report.metrics()["train_frames"] = set.total_frames();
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
}  // namespace sh::nn
