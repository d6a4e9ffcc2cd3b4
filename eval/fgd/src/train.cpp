#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <torch/torch.h>

#include "model.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/core/progress.h"
#include "sh/datasets/clips.h"
#include "sh/fgd/extractor.h"
#include "sh/motion/frame333.h"
#include "sh/nn/checkpoint.h"

namespace sh::fgd {

inline constexpr const char* kFgdFormat = "socialhumanoid-fgd";

namespace {

nlohmann::json config_json(const TrainFgdOptions& o) {
  return {{"window", o.window}, {"stride", o.stride}, {"batch", o.batch}, {"lr", o.lr}, {"schedule", o.schedule},
          {"warmup_steps", o.warmup_steps}, {"lr_final", o.lr_final}, {"geodesic_weight", o.geodesic_weight},
          {"velocity_weight", o.velocity_weight}, {"acceleration_weight", o.acceleration_weight}, {"data_init", o.data_init},
          {"init_min_std", o.init_min_std}, {"seed", o.seed}, {"splits", o.splits},
          {"max_steps", o.max_steps}, {"checkpoint_every", o.checkpoint_every}, {"threads", o.threads},
          {"workers", o.workers}};
}

void check_options(const TrainFgdOptions& o) {
  if (o.window < 16 || o.window % kDownsample != 0) {
    throw Error("train-fgd", "window must be a multiple of 16 frames, got " + std::to_string(o.window));
  }
  if (o.stride < 1 || o.batch < 1 || !(o.lr > 0.0) || o.max_steps < 0 || o.checkpoint_every < 1 || o.threads < 1 ||
      o.workers < 1 || o.log_every < 1) {
    throw Error("train-fgd", "stride, batch, checkpoint_every, log_every, threads and workers must be >= 1, lr > 0");
  }
  if (o.schedule != "constant" && o.schedule != "cosine") {
    throw Error("train-fgd", "schedule must be constant or cosine, got " + o.schedule);
  }
  if (o.warmup_steps < 0 || !(o.lr_final >= 0.0 && o.lr_final <= 1.0)) {
    throw Error("train-fgd", "warmup_steps must be >= 0 and lr_final in [0, 1]");
  }
}

// The settings that decide the numbers must match on resume; the rest may change.
void check_resumable(const nlohmann::json& saved, const TrainFgdOptions& o, const std::filesystem::path& path) {
  const nlohmann::json now = config_json(o);
  std::vector<std::string> keys{"window", "stride", "batch", "lr", "schedule", "warmup_steps", "geodesic_weight",
                                "velocity_weight", "acceleration_weight", "data_init", "init_min_std", "seed",
                                "splits"};
  if (o.schedule == "cosine") {
    keys.push_back("lr_final");
    keys.push_back("max_steps");
  }
  for (const std::string& k : keys) {
    // Runs saved before the schedule existed were constant, without warm-up.
    nlohmann::json was = saved.value(k, nlohmann::json());
    if (was.is_null() && k == "schedule") was = "constant";
    if (was.is_null() && k == "warmup_steps") was = 0;
    if (was.is_null() && k == "geodesic_weight") was = 10.0;
    if (was.is_null() && (k == "velocity_weight" || k == "acceleration_weight")) was = 1.0;
    if (was.is_null() && k == "data_init") was = false;
    if (was.is_null() && k == "init_min_std") was = now[k];
    if (was != now[k]) {
      throw Error(path.string(), "was trained with " + k + " = " + was.dump() +
                                     ", this run asks for " + now[k].dump() + " (use another --out to start afresh)");
    }
  }
}

// libtorch's optimisers key their per-parameter state by the tensor's address as text.
std::string adam_key(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

}  // namespace

double fgd_learning_rate(const TrainFgdOptions& o, int64_t step) {
  if (o.warmup_steps > 0 && step < o.warmup_steps) {
    return o.lr * static_cast<double>(step + 1) / static_cast<double>(o.warmup_steps);
  }
  if (o.schedule != "cosine") return o.lr;
  const int64_t span = o.max_steps - o.warmup_steps;
  if (span <= 0) return o.lr;
  const double t = std::min(1.0, static_cast<double>(step - o.warmup_steps) / static_cast<double>(span));
  return o.lr * (o.lr_final + (1.0 - o.lr_final) * 0.5 * (1.0 + std::cos(M_PI * t)));
}

TrainFgdResult train_fgd(const TrainFgdOptions& o) {
  check_options(o);
  const auto t0 = std::chrono::steady_clock::now();
  torch::set_num_threads(o.threads);
  std::filesystem::create_directories(o.out);
  const std::filesystem::path ckpt_path = o.out / "checkpoint.pt";

  datasets::ClipSetOptions set_options;
  set_options.splits = o.splits;
  set_options.threads = o.workers;
  const datasets::ClipSet set = datasets::load_clip_set(o.data, set_options);
  const std::vector<datasets::Window> windows = datasets::make_windows(set, o.window, o.stride);
  if (windows.empty()) {
    throw Error(o.data.string(), "no clip is " + std::to_string(o.window) + " frames long: nothing to train on");
  }
  std::vector<int> emotions;
  for (const auto& w : windows) emotions.push_back(set.clips[static_cast<size_t>(w.clip)].emotion);
  datasets::SamplerOptions sampler_options;
  sampler_options.seed = o.seed;
  const datasets::WindowSampler sampler(emotions, sampler_options);

  torch::manual_seed(static_cast<uint64_t>(o.seed));
  MotionAutoencoder model;
  if (o.data_init) {
    const motion::NormStats stats = datasets::compute_clip_stats(set);
    const torch::Tensor mean = torch::from_blob(const_cast<double*>(stats.mean.data()), {stats.dims()}, torch::kFloat64);
    const torch::Tensor sd = torch::from_blob(const_cast<double*>(stats.std.data()), {stats.dims()}, torch::kFloat64);
    init_from_data(*model, mean.narrow(0, 0, kInputChannels), sd.narrow(0, 0, kInputChannels), o.init_min_std);
  }
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(o.lr));
  const auto named = model->named_parameters();

  TrainFgdResult result;
  result.windows = static_cast<int64_t>(windows.size());
  int64_t step = 0;
  if (std::filesystem::exists(ckpt_path)) {
    const nn::Checkpoint c = nn::load_checkpoint(ckpt_path, kFgdFormat);
    check_resumable(c.meta.value("config", nlohmann::json::object()), o, ckpt_path);
    nn::load_module_state(*model, c, "model.", ckpt_path);
    step = c.meta.value("step", int64_t{0});
    const auto it = c.tensors.find("optim.step");
    if (step > 0) {
      if (it == c.tensors.end()) throw Error(ckpt_path.string(), "missing tensor 'optim.step'");
      for (const auto& p : named) {
        auto state = std::make_unique<torch::optim::AdamParamState>();
        for (const char* which : {".exp_avg", ".exp_avg_sq"}) {
          const auto t = c.tensors.find("optim." + p.key() + which);
          if (t == c.tensors.end() || !t->second.sizes().equals(p.value().sizes())) {
            throw Error(ckpt_path.string(), "missing or mis-shaped optimiser tensor 'optim." + p.key() + which + "'");
          }
          if (std::string(which) == ".exp_avg") state->exp_avg(t->second.clone());
          else state->exp_avg_sq(t->second.clone());
        }
        state->step(it->second.item<int64_t>());
        optimizer.state()[adam_key(p.value())] = std::move(state);
      }
    }
    result.resumed = true;
  }
  result.start_step = step;
  write_file_atomic(o.out / "config.json", config_json(o).dump(2) + "\n");

  // scalars.csv: rows after the checkpoint's step belong to a run that did not finish.
  const std::filesystem::path csv = o.out / "scalars.csv";
  std::string kept = "step,loss,geodesic_deg,windows_per_s\n";
  if (result.resumed && std::filesystem::exists(csv)) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      if (!line.empty() && std::stoll(line.substr(0, line.find(','))) <= step) kept += line + "\n";
    }
  }
  write_file_atomic(csv, kept);
  std::ofstream log(csv, std::ios::app);

  auto save = [&](int64_t at) {
    nn::Checkpoint c;
    c.meta = {{"format", kFgdFormat}, {"version", 1}, {"step", at}, {"config", config_json(o)},
              {"input_channels", kInputChannels}, {"feature_channels", kFeatureChannels}};
    nn::add_module_state(*model, "model.", &c);
    int64_t adam_step = 0;
    for (const auto& p : named) {
      const auto s = optimizer.state().find(adam_key(p.value()));
      if (s == optimizer.state().end()) continue;
      const auto& a = static_cast<const torch::optim::AdamParamState&>(*s->second);
      c.tensors["optim." + p.key() + ".exp_avg"] = a.exp_avg().clone();
      c.tensors["optim." + p.key() + ".exp_avg_sq"] = a.exp_avg_sq().clone();
      adam_step = a.step();
    }
    c.tensors["optim.step"] = torch::tensor(adam_step, torch::kInt64);
    nn::save_checkpoint(ckpt_path, c);
  };

  datasets::BatchLoader::Options loader_options;
  loader_options.batch_size = o.batch;
  loader_options.length = o.window;
  loader_options.workers = o.workers;
  loader_options.first_batch = step;
  datasets::BatchLoader loader(set, windows, sampler, nullptr, loader_options);
  Progress progress("train-fgd", o.max_steps);
  model->train();
  const auto loop_start = std::chrono::steady_clock::now();
  int64_t seen = 0;
  while (step < o.max_steps) {
    const datasets::WindowBatch b = loader.next();
    // (B, T, 333) -> the 330 rotation channels, (B, 330, T).
    const torch::Tensor all = torch::from_blob(const_cast<float*>(b.data.data()), {b.size, b.length, b.dims}, torch::kFloat32);
    const torch::Tensor x = all.narrow(2, 0, kInputChannels).transpose(1, 2).contiguous();
    const double lr = fgd_learning_rate(o, step);
    for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    torch::Tensor geodesic;
    const torch::Tensor loss = reconstruction_loss(model->decoder->forward(model->encoder->forward(x)), x, &geodesic,
                                                  {o.geodesic_weight, o.velocity_weight, o.acceleration_weight});
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    ++step;
    seen += b.size;
    const double l = loss.item<double>();
    result.losses.push_back(l);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
    const double rate = secs > 0 ? static_cast<double>(seen) / secs : 0.0;
    const double deg = geodesic.item<double>() * 180.0 / M_PI;
    if (step % o.log_every == 0 || step == o.max_steps) {
      log << step << "," << l << "," << deg << "," << rate << "\n" << std::flush;
    }
    if (o.show_progress) {
      char status[96];
      std::snprintf(status, sizeof status, "loss %.4f  geodesic %.2f deg  %.0f windows/s", l, deg, rate);
      progress.update(step, status);
    }
    if (step % o.checkpoint_every == 0 || step == o.max_steps) save(step);
    if (o.on_step) o.on_step(step, l);
  }
  if (o.show_progress) progress.finish();
  if (step == result.start_step && !std::filesystem::exists(ckpt_path)) save(step);
  result.end_step = step;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double loop = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
  result.windows_per_s = loop > 0 ? static_cast<double>(seen) / loop : 0.0;
  result.report = {{"start_step", result.start_step}, {"end_step", result.end_step}, {"resumed", result.resumed},
                   {"windows", result.windows}, {"clips", set.clips.size()}, {"seconds", result.seconds},
                   {"windows_per_s", result.windows_per_s},
                   {"final_loss", result.losses.empty() ? nlohmann::json() : nlohmann::json(result.losses.back())}};
  return result;
}

struct FgdExtractor::Impl {
  MotionEncoder encoder;
  int64_t step = 0;
};

FgdExtractor::FgdExtractor() : impl_(std::make_unique<Impl>()) {}
FgdExtractor::~FgdExtractor() = default;
FgdExtractor::FgdExtractor(FgdExtractor&&) noexcept = default;
FgdExtractor& FgdExtractor::operator=(FgdExtractor&&) noexcept = default;

FgdExtractor FgdExtractor::load(const std::filesystem::path& run_or_checkpoint) {
  const std::filesystem::path path = std::filesystem::is_directory(run_or_checkpoint)
                                         ? run_or_checkpoint / "checkpoint.pt"
                                         : run_or_checkpoint;
  const nn::Checkpoint c = nn::load_checkpoint(path, kFgdFormat);
  FgdExtractor e;
  // Only the encoder's tensors: the decoder is for training.
  nn::Checkpoint enc;
  enc.meta = c.meta;
  for (const auto& [k, v] : c.tensors) {
    if (k.rfind("model.encoder.", 0) == 0) enc.tensors[k] = v;
  }
  nn::load_module_state(*e.impl_->encoder, enc, "model.encoder.", path);
  e.impl_->encoder->eval();
  e.impl_->step = c.meta.value("step", int64_t{0});
  return e;
}

int64_t FgdExtractor::step() const { return impl_->step; }

motion::RowMatrixXd FgdExtractor::features(const motion::RowMatrixXf& frames) const {
  if (frames.cols() != 333 && frames.cols() != kInputChannels) {
    throw std::invalid_argument("FgdExtractor::features: frames must be T x 333 or T x 330, got " +
                                std::to_string(frames.cols()) + " columns");
  }
  const int64_t t = frames.rows() / kDownsample * kDownsample;
  if (t < kDownsample) throw std::invalid_argument("FgdExtractor::features: needs at least 16 frames");
  if (!frames.allFinite()) throw std::invalid_argument("FgdExtractor::features: NaN or inf in frames");
  torch::NoGradGuard no_grad;
  const torch::Tensor all = torch::from_blob(const_cast<float*>(frames.data()), {frames.rows(), frames.cols()}, torch::kFloat32);
  const torch::Tensor x = all.narrow(0, 0, t).narrow(1, 0, kInputChannels).transpose(0, 1).unsqueeze(0).contiguous();
  const torch::Tensor z = impl_->encoder->forward(x).squeeze(0).transpose(0, 1).contiguous().to(torch::kFloat64);
  motion::RowMatrixXd out(z.size(0), z.size(1));
  std::memcpy(out.data(), z.data_ptr<double>(), sizeof(double) * static_cast<size_t>(out.size()));
  return out;
}

motion::RowMatrixXd FgdExtractor::features(const motion::Clip& clip) const {
  return features(motion::RowMatrixXf(motion::encode_frames(clip.poses, clip.trans).cast<float>()));
}

}  // namespace sh::fgd
