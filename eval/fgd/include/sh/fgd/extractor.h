// The FGD feature extractor: the toolkit's own motion autoencoder (the published
// AESKConv_240_100.bin weights are not available offline), its training, and features for
// the Frechet distance (sh/eval/frechet.h). Torch-free interface; see src/model.h.
//
// Input: 55 joint rotations as 6D (the first 330 columns of the 333-d frame), not normalised,
// 30 fps; translation unused. Output: one 240-d feature per 16 frames (a clip is cut to a
// multiple of 16 frames first, as the reference cuts to its test length).
//
// A run folder holds checkpoint.pt (torch::pickle_save dict: "__meta__" JSON, "model.<name>",
// "optim.<name>.exp_avg|exp_avg_sq", "optim.step"; format "socialhumanoid-fgd"), config.json,
// scalars.csv (step, loss, geodesic_deg, windows_per_s) and report.json. Training on a folder
// with a checkpoint resumes at its step with the same data order, so the losses from there equal
// an uninterrupted run's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/motion/clip.h"
#include "sh/motion/types.h"

namespace sh::fgd {

struct TrainFgdOptions {
  std::filesystem::path data;  // BEAT2-layout folder
  std::filesystem::path out;   // run folder
  std::vector<std::string> splits{"train"};
  // The defaults are the recipe measured in docs/evaluation.md (FGD section): the reference's
  // windows and loss, with a smaller batch, a higher peak rate decayed by a cosine, and the
  // data-dependent initialisation, because the reference's 100 epochs of BEAT2 at lr 1e-4 are
  // out of reach on a CPU.
  int window = 64;   // frames, a multiple of 16
  int stride = 20;
  int batch = 8;
  double lr = 3e-3;
  // "cosine": linear warm-up over warmup_steps, then cosine decay to lr_final * lr at max_steps
  // (max_steps then decides the numbers, so a resume must keep it); "constant": lr throughout.
  std::string schedule = "cosine";
  int64_t warmup_steps = 20;
  double lr_final = 0.05;
  // Loss weights: geodesic angle (radians) and the L1 of the rotation matrices' velocity and
  // acceleration. The reference AE uses 10, 1, 1.
  double geodesic_weight = 10.0, velocity_weight = 1.0, acceleration_weight = 1.0;
  // Start from the training data's per-channel 6D statistics folded into the first encoder and
  // last decoder layer (see init_from_data in src/model.h); the architecture and the raw-6D
  // input are unchanged. std floored at init_min_std.
  bool data_init = true;
  double init_min_std = 0.01;
  int64_t max_steps = 1500;
  int64_t checkpoint_every = 200;
  int64_t log_every = 10;
  // libtorch threads. 1 by default: on a shared 2-core machine two threads ran at 3 windows/s
  // against one thread's 39 (OpenMP threads spin while they wait for a core).
  int threads = 1;
  int workers = 1;
  uint64_t seed = 1;
  bool show_progress = true;
  std::function<void(int64_t step, double loss)> on_step;  // may throw (tests simulate a crash)
};

struct TrainFgdResult {
  int64_t start_step = 0, end_step = 0;
  bool resumed = false;
  double seconds = 0.0, windows_per_s = 0.0;
  int64_t windows = 0;
  std::vector<double> losses;  // of the steps run here
  nlohmann::json report;
};

TrainFgdResult train_fgd(const TrainFgdOptions& options);
// The learning rate of step `step` (0-based) under the options' schedule.
double fgd_learning_rate(const TrainFgdOptions& options, int64_t step);

class FgdExtractor {
 public:
  FgdExtractor();
  ~FgdExtractor();
  FgdExtractor(FgdExtractor&&) noexcept;
  FgdExtractor& operator=(FgdExtractor&&) noexcept;

  // A run folder (its checkpoint.pt) or a checkpoint file. sh::Error naming the file when it is
  // missing, truncated, of another format or of other sizes.
  static FgdExtractor load(const std::filesystem::path& run_or_checkpoint);

  // frames: T x 333 or T x 330 (6D rotations first); T >= 16. Returns floor(T / 16) x 240.
  motion::RowMatrixXd features(const motion::RowMatrixXf& frames) const;
  motion::RowMatrixXd features(const motion::Clip& clip) const;
  int64_t step() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::fgd
