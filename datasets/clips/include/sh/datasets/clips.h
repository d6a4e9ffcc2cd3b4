// Training data for the motion models: the clips of a BEAT2-layout folder as 333-d frames,
// cut into fixed-length windows, visited in a seeded order, assembled into normalised batches
// on worker threads.
//
// Determinism: the order of windows depends only on (seed, batch index), never on thread
// timing, so batch k of a run is the same whether the run started at 0 or resumed at k. That
// is what makes a resumed training run equal an uninterrupted one.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sh/motion/normalize.h"
#include "sh/motion/types.h"

namespace sh::datasets {

struct ClipSetOptions {
  // Splits of train_test_split.csv to take ("train", "val", "test", "additional"), or "all".
  // A folder without a csv has no splits: every clip then counts as "train" (with a warning),
  // so a loose folder of clips can still be trained on.
  std::vector<std::string> splits = {"train"};
  std::vector<int> speakers;  // BEAT2 speaker ids to keep; empty = all
  double fps = 30.0;          // clips at another rate are resampled to this one
  int threads = 1;            // npz files read in parallel
};

struct ClipFrames {
  std::string id;
  std::string split;
  int speaker = -1;  // BEAT2 speaker id (1-30), -1 unknown
  int emotion = -1;  // 0..7, -1 unknown
  motion::RowMatrixXf frames;  // T x 333, not normalised
  Eigen::VectorXd betas;       // the clip's shape (for FK metrics)
  Eigen::Vector2d origin_xz{0, 0};  // root x, z of frame 0 (to decode translation back)
  int length() const { return static_cast<int>(frames.rows()); }
};

struct ClipSet {
  std::filesystem::path root;
  std::vector<ClipFrames> clips;  // in the folder's order (scan_beat2: by id)
  std::vector<std::string> warnings;
  int64_t total_frames() const;
};

// Reads the motion of every selected clip. sh::Error if the folder does not scan, a motion
// file does not read, or nothing is selected ("<dir>: no clips in split train").
ClipSet load_clip_set(const std::filesystem::path& dir, const ClipSetOptions& options = {});

// Per-dimension statistics over every frame of the set (the train split: stored with the
// checkpoint, so the model is always fed the normalisation it was trained with).
motion::NormStats compute_clip_stats(const ClipSet& set, double min_std = 1e-8);

struct Window {
  int clip = 0;
  int start = 0;
};
// Windows [start, start + length) with start = 0, stride, 2 stride, ...; clips shorter than
// `length` give none. std::invalid_argument for length or stride < 1.
std::vector<Window> make_windows(const ClipSet& set, int length, int stride);

struct SamplerOptions {
  uint64_t seed = 0;
  bool shuffle = true;
  // Each draw picks an emotion uniformly among those present, then a window of it uniformly
  // (with replacement), so rare emotions are seen as often as neutral.
  bool balance_emotions = false;
};

// The endless stream of window indices, epoch after epoch. Epoch e is a permutation of all
// windows seeded by (seed, e) (or, when balancing, as many balanced draws); the stream item i
// is epoch i / N, position i % N. Thread-safe.
class WindowSampler {
 public:
  WindowSampler(std::vector<int> window_emotions, SamplerOptions options);
  int64_t epoch_size() const { return static_cast<int64_t>(emotions_.size()); }
  // Stream items [batch * size, (batch + 1) * size).
  std::vector<int> batch(int64_t batch_index, int size) const;
  std::vector<int> epoch(int64_t e) const;

 private:
  std::vector<int> emotions_;
  SamplerOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<int64_t, std::vector<int>> cache_;  // a few recent epochs
};

struct WindowBatch {
  int64_t index = 0;  // batch number in the stream
  int size = 0, length = 0, dims = 0;
  std::vector<float> data;  // size x length x dims, row-major, normalised with the given stats
  std::vector<int> speakers, emotions;
  std::vector<Window> windows;
};

// One batch, built on the calling thread. stats may be null (no normalisation).
WindowBatch make_batch(const ClipSet& set, const std::vector<Window>& windows,
                       const std::vector<int>& indices, int length, const motion::NormStats* stats);

// Builds batches first_batch, first_batch + 1, ... on `workers` threads, at most `prefetch`
// ahead of the consumer; next() hands them out in order. The set, windows and stats must
// outlive the loader.
class BatchLoader {
 public:
  struct Options {
    int batch_size = 32;
    int length = 64;
    int workers = 2;
    int prefetch = 4;
    int64_t first_batch = 0;
  };
  BatchLoader(const ClipSet& set, const std::vector<Window>& windows, const WindowSampler& sampler,
              const motion::NormStats* stats, Options options);
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;
  ~BatchLoader();
  WindowBatch next();

 private:
  void work();
  const ClipSet& set_;
  const std::vector<Window>& windows_;
  const WindowSampler& sampler_;
  const motion::NormStats* stats_;
  Options options_;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::map<int64_t, WindowBatch> done_;
  int64_t next_to_build_, next_to_give_;
  bool stop_ = false;
  std::string error_;  // a worker's exception, rethrown by next()
  std::vector<std::thread> threads_;
};

}  // namespace sh::datasets
