#include "sh/nn/train.h"

#include <ATen/CPUGeneratorImpl.h>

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

double lr_at(const RvqTrainConfig& t, int64_t step) {
  double lr = t.lr;
  if (t.warmup_steps > 0 && step < t.warmup_steps) lr *= double(step) / t.warmup_steps;
  for (int64_t m : t.milestones) {
    if (step >= m) lr *= t.gamma;
  }
  return lr;
}

// libtorch's optimisers key their per-parameter state by the tensor's address as text.
std::string optim_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

torch::Tensor cpu_rng_state() {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void set_cpu_rng_state(const torch::Tensor& state) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(state);
}

// Keys that may change when a run is resumed: how long and how it runs, not what it learns.
bool may_change(const std::string& section, const std::string& key) {
  static const std::vector<std::string> train_keys = {"max_steps", "threads", "workers", "prefetch",
                                                      "device", "checkpoint_every", "log_every"};
  return section == "train" && std::find(train_keys.begin(), train_keys.end(), key) != train_keys.end();
}

void require_same_run(const json& saved, const json& now, const fs::path& where) {
  for (const char* section : {"model", "train", "data"}) {
    for (auto it = saved[section].begin(); it != saved[section].end(); ++it) {
      if (may_change(section, it.key())) continue;
      const json other = now[section].value(it.key(), json());
      if (other != it.value()) {
        throw Error(where.string(), std::string("the run was made with ") + section + "." + it.key() + " = " +
                                        it.value().dump() + ", this config has " + other.dump() +
                                        " (resume with the same config, or use a new --out)");
      }
    }
  }
}

std::string format_row(const std::vector<std::string>& columns, const std::map<std::string, double>& s) {
  std::string row;
  char buf[64];
  for (size_t i = 0; i < columns.size(); ++i) {
    auto it = s.find(columns[i]);
    std::snprintf(buf, sizeof buf, "%.9g", it == s.end() ? std::nan("") : it->second);
    row += (i ? "," : "") + std::string(columns[i] == "step" ? std::to_string(int64_t(it->second)) : buf);
  }
  return row + "\n";
}

// Keeps the header and the rows up to `step`: rows logged after the checkpoint belong to a
// run that did not survive.
void truncate_csv(const fs::path& csv, int64_t step, const std::string& header) {
  std::string kept = header;
  if (fs::exists(csv)) {
    std::istringstream in(read_file(csv));
    std::string line;
    std::getline(in, line);  // old header
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const int64_t s = std::stoll(line.substr(0, line.find(',')));
      if (s <= step) kept += line + "\n";
    }
  }
  write_file_atomic(csv, kept);
}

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
    require_same_run(resume.meta.at("config"), resolved, ckpt_path);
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
    if (result.resumed) {
      for (const auto& param : p.model->named_parameters(true)) {
        const std::string key = "optim." + name + "." + param.key();
        const auto m = resume.tensors.find(key + ".exp_avg"), v = resume.tensors.find(key + ".exp_avg_sq"),
                   n = resume.tensors.find(key + ".step");
        const int found = (m != resume.tensors.end()) + (v != resume.tensors.end()) + (n != resume.tensors.end());
        if (found == 0) continue;  // a parameter that never had a gradient has no state
        if (found != 3) throw Error(ckpt_path.string(), "incomplete optimiser state for '" + key + "'");
        for (const auto& it : {m, v}) {
          if (it->second.sizes() != param.value().sizes()) {
            throw Error(ckpt_path.string(), "tensor '" + it->first + "' has shape " + shape_string(it->second) +
                                                ", expected " + shape_string(param.value()));
          }
        }
        auto state = std::make_unique<torch::optim::AdamWParamState>();
        state->exp_avg(m->second.to(device).clone());
        state->exp_avg_sq(v->second.to(device).clone());
        state->step(n->second.item<int64_t>());
        p.optim->state()[optim_key(param.value())] = std::move(state);
      }
    }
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

  const std::vector<std::string> columns = scalar_columns(t.parts);
  std::string header;
  for (size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  header += "\n";
  truncate_csv(csv_path, result.start_step, header);
  std::ofstream csv(csv_path, std::ios::app);
  if (!csv) throw Error(csv_path.string(), "cannot open for writing");

  auto save = [&](int64_t step, double elapsed) {
    Checkpoint c;
    json part_dims = json::object();
    for (const auto& p : parts) part_dims[p.name] = motion::part_dims(p.part);
    c.meta = {{"format", kCheckpointFormat}, {"version", kCheckpointVersion}, {"step", step},
              {"config", resolved},          {"parts", part_dims},            {"elapsed_s", elapsed},
              {"data", options.data.string()}, {"windows", result.windows},   {"train_frames", set.total_frames()}};
    for (const auto& p : parts) {
      add_module_state(*p.model, p.name + ".", &c);
      for (const auto& param : p.model->named_parameters(true)) {
        const auto it = p.optim->state().find(optim_key(param.value()));
        if (it == p.optim->state().end()) continue;
        const auto& a = static_cast<const torch::optim::AdamWParamState&>(*it->second);
        const std::string key = "optim." + p.name + "." + param.key();
        c.tensors[key + ".exp_avg"] = a.exp_avg().to(torch::kCPU).clone();
        c.tensors[key + ".exp_avg_sq"] = a.exp_avg_sq().to(torch::kCPU).clone();
        c.tensors[key + ".step"] = torch::tensor(a.step(), torch::kInt64);
      }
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
      const double lr = lr_at(t, step);
      const torch::Tensor x =
          torch::from_blob(const_cast<float*>(batch.data.data()), {batch.size, batch.length, batch.dims}, torch::kFloat32)
              .to(device);
      std::map<std::string, double> s;
      double total = 0;
      for (auto& p : parts) {
        const torch::Tensor xp = x.index_select(2, p.columns);
        const VaeResult r = p.model->forward(xp);
        r.loss.backward();
        for (auto& group : p.optim->param_groups()) {
          static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
        }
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
        csv << format_row(columns, s);
        csv.flush();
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
