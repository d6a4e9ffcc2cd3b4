#include "sh/datasets/clips.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/motion/frame333.h"
#include "sh/motion/resample.h"

namespace sh::datasets {
namespace fs = std::filesystem;
namespace {

bool wanted_split(const std::vector<std::string>& splits, const std::string& split) {
  for (const auto& s : splits) {
    if (s == "all" || s == split) return true;
  }
  return false;
}

// splitmix64: decorrelates (seed, epoch) pairs into independent generator seeds.
uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A small generator of our own: std::uniform_int_distribution differs between standard
// libraries, and the data order must not.
struct Rng {
  uint64_t state;
  explicit Rng(uint64_t seed) : state(seed) {}
  uint64_t next() { return state = mix(state); }
  // Uniform in [0, n) by rejection (no modulo bias).
  uint64_t below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t r;
    do r = next(); while (r >= limit);
    return r % n;
  }
};

}  // namespace

int64_t ClipSet::total_frames() const {
  int64_t n = 0;
  for (const auto& c : clips) n += c.length();
  return n;
}

ClipSet load_clip_set(const fs::path& dir, const ClipSetOptions& options) {
  const Beat2Folder folder = scan_beat2(dir);
  ClipSet set;
  set.root = dir;
  const bool has_splits = !folder.split_csv.empty();
  if (!has_splits) {
    set.warnings.push_back(dir.string() + ": no train_test_split.csv; every clip counts as train");
  }
  std::vector<const ClipEntry*> chosen;
  for (const ClipEntry& e : folder.clips) {
    if (e.motion.empty()) continue;
    const std::string split = has_splits ? e.split : "train";
    if (!wanted_split(options.splits, split)) continue;
    if (!options.speakers.empty() &&
        std::find(options.speakers.begin(), options.speakers.end(), e.name.speaker) == options.speakers.end()) {
      continue;
    }
    chosen.push_back(&e);
  }
  if (chosen.empty()) {
    std::string what;
    for (const auto& s : options.splits) what += (what.empty() ? "" : "/") + s;
    throw Error(dir.string(), "no clips with motion in split " + what +
                                  (options.speakers.empty() ? "" : " for the chosen speakers"));
  }
  set.clips.resize(chosen.size());
  std::atomic<size_t> next{0};
  std::mutex error_mutex;
  std::string error_path, error_problem;
  auto work = [&] {
    for (size_t i = next++; i < chosen.size(); i = next++) {
      try {
        const ClipEntry& e = *chosen[i];
        motion::Clip clip = read_beat2_npz(e.motion);
        if (std::abs(clip.fps - options.fps) > 1e-6) {
          clip.poses = motion::resample_axis_angle(clip.poses, clip.fps, options.fps);
          clip.trans = motion::resample_linear(clip.trans, clip.fps, options.fps);
        }
        ClipFrames& c = set.clips[i];
        c.id = e.id;
        c.split = has_splits ? e.split : "train";
        c.speaker = e.name.speaker;
        c.emotion = e.name.emotion;
        c.frames = motion::encode_frames(clip.poses, clip.trans).cast<float>();
        c.betas = clip.betas;
        c.origin_xz = {clip.trans(0, 0), clip.trans(0, 2)};
      } catch (const Error& err) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error_path.empty()) { error_path = err.path(); error_problem = err.problem(); }
      } catch (const std::exception& err) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error_path.empty()) { error_path = chosen[i]->motion.string(); error_problem = err.what(); }
      }
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(chosen.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (!error_path.empty()) throw Error(error_path, error_problem);
  return set;
}

motion::NormStats compute_clip_stats(const ClipSet& set, double min_std) {
  // Two passes in double (mean, then squared deviations): float sums over ~10^5 frames lose
  // digits, and the one-pass formula cancels badly for the near-constant jaw channels.
  const int dims = set.clips.empty() ? 0 : static_cast<int>(set.clips[0].frames.cols());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dims);
  int64_t n = 0;
  for (const auto& c : set.clips) {
    sum += c.frames.cast<double>().colwise().sum().transpose();
    n += c.length();
  }
  if (n == 0) throw Error(set.root.string(), "no frames to compute normalisation statistics from");
  motion::NormStats stats;
  stats.mean = sum / double(n);
  Eigen::VectorXd sq = Eigen::VectorXd::Zero(dims);
  for (const auto& c : set.clips) {
    const motion::RowMatrixXd d = c.frames.cast<double>().rowwise() - stats.mean.transpose();
    sq += d.array().square().matrix().colwise().sum().transpose();
  }
  stats.std = (sq / double(n)).cwiseSqrt().cwiseMax(min_std);
  return stats;
}

std::vector<Window> make_windows(const ClipSet& set, int length, int stride) {
  if (length < 1 || stride < 1) throw std::invalid_argument("window length and stride must be >= 1");
  std::vector<Window> out;
  for (int c = 0; c < static_cast<int>(set.clips.size()); ++c) {
    for (int s = 0; s + length <= set.clips[c].length(); s += stride) out.push_back({c, s});
  }
  return out;
}

WindowSampler::WindowSampler(std::vector<int> window_emotions, SamplerOptions options)
    : emotions_(std::move(window_emotions)), options_(options) {
  if (emotions_.empty()) throw std::invalid_argument("WindowSampler: no windows");
}

std::vector<int> WindowSampler::epoch(int64_t e) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = cache_.find(e);
    if (it != cache_.end()) return it->second;
  }
  const int n = static_cast<int>(emotions_.size());
  std::vector<int> order(n);
  Rng rng(mix(options_.seed ^ mix(static_cast<uint64_t>(e) + 1)));
  if (options_.balance_emotions) {
    std::map<int, std::vector<int>> by_emotion;
    for (int i = 0; i < n; ++i) by_emotion[emotions_[i]].push_back(i);
    std::vector<const std::vector<int>*> groups;
    for (const auto& kv : by_emotion) groups.push_back(&kv.second);
    for (int i = 0; i < n; ++i) {
      const auto& g = *groups[rng.below(groups.size())];
      order[i] = g[rng.below(g.size())];
    }
  } else {
    for (int i = 0; i < n; ++i) order[i] = i;
    if (options_.shuffle) {
      for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(static_cast<uint64_t>(i) + 1)]);
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (cache_.size() >= 4) cache_.erase(cache_.begin());
  cache_[e] = order;
  return order;
}

std::vector<int> WindowSampler::batch(int64_t batch_index, int size) const {
  std::vector<int> out;
  out.reserve(size);
  const int64_t n = epoch_size();
  int64_t item = batch_index * size;
  while (static_cast<int>(out.size()) < size) {
    const int64_t e = item / n;
    const std::vector<int> order = epoch(e);
    for (int64_t p = item % n; p < n && static_cast<int>(out.size()) < size; ++p, ++item) out.push_back(order[p]);
  }
  return out;
}

WindowBatch make_batch(const ClipSet& set, const std::vector<Window>& windows,
                       const std::vector<int>& indices, int length, const motion::NormStats* stats) {
  WindowBatch b;
  b.size = static_cast<int>(indices.size());
  b.length = length;
  b.dims = set.clips.empty() ? 0 : static_cast<int>(set.clips[0].frames.cols());
  b.data.resize(static_cast<size_t>(b.size) * length * b.dims);
  Eigen::ArrayXf mean, inv_std;
  if (stats) {
    if (stats->dims() != b.dims) throw std::invalid_argument("make_batch: statistics do not match the frames");
    mean = stats->mean.cast<float>().array();
    inv_std = stats->std.cast<float>().array().inverse();
  }
  for (int i = 0; i < b.size; ++i) {
    const Window& w = windows.at(indices[i]);
    const ClipFrames& c = set.clips.at(w.clip);
    b.windows.push_back(w);
    b.speakers.push_back(c.speaker);
    b.emotions.push_back(c.emotion);
    for (int t = 0; t < length; ++t) {
      Eigen::Map<Eigen::ArrayXf> dst(b.data.data() + (static_cast<size_t>(i) * length + t) * b.dims, b.dims);
      dst = c.frames.row(w.start + t).transpose().array();
      if (stats) dst = (dst - mean) * inv_std;
    }
  }
  return b;
}

BatchLoader::BatchLoader(const ClipSet& set, const std::vector<Window>& windows, const WindowSampler& sampler,
                         const motion::NormStats* stats, Options options)
    : set_(set), windows_(windows), sampler_(sampler), stats_(stats), options_(options),
      next_to_build_(options.first_batch), next_to_give_(options.first_batch) {
  options_.prefetch = std::max(1, options_.prefetch);
  for (int t = 0; t < std::max(1, options_.workers); ++t) threads_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_.notify_all();
  ready_.notify_all();
  for (auto& t : threads_) t.join();
}

void BatchLoader::work() {
  for (;;) {
    int64_t index;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_.wait(lock, [&] { return stop_ || next_to_build_ < next_to_give_ + options_.prefetch; });
      if (stop_) return;
      index = next_to_build_++;
    }
    WindowBatch b;
    std::string error;
    try {
      b = make_batch(set_, windows_, sampler_.batch(index, options_.batch_size), options_.length, stats_);
      b.index = index;
    } catch (const std::exception& e) {
      error = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error.empty() && error_.empty()) error_ = error;
      done_[index] = std::move(b);
    }
    ready_.notify_all();
  }
}

WindowBatch BatchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  ready_.wait(lock, [&] { return !error_.empty() || done_.count(next_to_give_) != 0; });
  if (!error_.empty()) throw std::runtime_error("batch loader: " + error_);
  WindowBatch b = std::move(done_[next_to_give_]);
  done_.erase(next_to_give_);
  ++next_to_give_;
  lock.unlock();
  space_.notify_all();
  return b;
}

}  // namespace sh::datasets
