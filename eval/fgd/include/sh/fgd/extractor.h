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
  int window = 64;   // frames, a multiple of 16
  int stride = 20;
  int batch = 32;
  double lr = 1e-4;
  int64_t max_steps = 2000;
  int64_t checkpoint_every = 200;
  int64_t log_every = 10;
  int threads = 2;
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
