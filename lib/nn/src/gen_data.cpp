#include "sh/nn/gen_data.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "sh/audio/features.h"
#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/datasets/clips.h"
#include "sh/io/wav.h"

namespace sh::nn {
namespace fs = std::filesystem;

GenDataset load_gen_dataset(const fs::path& dir, const RvqTokenizer& tokenizer, const GenDataOptions& options) {
  datasets::ClipSetOptions co;
  co.splits = options.splits;
  co.speakers = options.speakers;
  co.threads = options.threads;
  const datasets::ClipSet motion = datasets::load_clip_set(dir, co);
  std::map<std::string, fs::path> audio_of;
  for (const auto& e : datasets::scan_beat2(dir).clips) {
    if (!e.audio.empty()) audio_of[e.id] = e.audio;
  }
  GenDataset set;
  set.root = dir;
  set.warnings = motion.warnings;
  const std::vector<motion::Part> parts = tokenizer.parts();
  set.parts = static_cast<int>(parts.size());
  set.latent_dim = tokenizer.config().model.code_dim;
  set.frames_per_token = tokenizer.config().model.downsample();
  std::vector<size_t> chosen;
  for (size_t i = 0; i < motion.clips.size(); ++i) {
    if (audio_of.count(motion.clips[i].id)) {
      chosen.push_back(i);
    } else {
      set.warnings.push_back(motion.clips[i].id + ": no wav, skipped (the generator trains on speech)");
    }
  }
  if (chosen.empty()) throw Error(dir.string(), "no clip of the chosen splits has both motion and a wav");
  set.clips.resize(chosen.size());
  std::atomic<size_t> next{0};
  std::mutex error_mutex;
  std::string error;
  auto work = [&] {
    for (size_t k; (k = next.fetch_add(1)) < chosen.size();) {
      try {
        const datasets::ClipFrames& c = motion.clips[chosen[k]];
        GenClip g;
        g.id = c.id;
        g.split = c.split;
        g.speaker = c.speaker;
        g.emotion = c.emotion;
        const Encoded e = tokenizer.encode(c.frames.cast<double>());
        const int tokens = static_cast<int>(e.parts.front().latent.rows());
        g.latents.resize(tokens, set.parts * set.latent_dim);
        for (int p = 0; p < set.parts; ++p) {
          const PartTokens* pt = e.find(parts[static_cast<size_t>(p)]);
          g.latents.middleCols(p * set.latent_dim, set.latent_dim) = pt->latent;
        }
        const io::Audio a = io::read_wav_16k(audio_of.at(c.id));
        const int64_t frames = int64_t(tokens) * set.frames_per_token;
        if (options.audio_input == "wav") {
          g.audio = audio::sample_features(a.samples, a.sample_rate, frames).values;
        } else {
          audio::FrameFeatureOptions fo;
          fo.num_frames = frames;
          g.audio = audio::frame_features(a.samples, a.sample_rate, fo).values;
        }
        set.clips[k] = std::move(g);
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error.empty()) error = ex.what();
      }
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(chosen.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (!error.empty()) throw Error(dir.string(), error);
  return set;
}

AudioNorm compute_audio_norm(const GenDataset& set, int channels) {
  const int cols = set.clips.empty() ? 0 : static_cast<int>(set.clips.front().audio.cols());
  const int groups = channels > 0 ? channels : cols;
  if (groups == 0) return {};
  if (cols % groups != 0)
    throw std::invalid_argument("compute_audio_norm: " + std::to_string(cols) + " columns in " +
                                std::to_string(groups) + " channels");
  const int width = cols / groups;
  std::vector<double> sum(groups, 0.0), sq(groups, 0.0);
  double n = 0;
  for (const auto& c : set.clips) {
    for (int j = 0; j < cols; ++j) {
      sum[j / width] += c.audio.col(j).cast<double>().sum();
      sq[j / width] += c.audio.col(j).cast<double>().squaredNorm();
    }
    n += double(c.audio.rows()) * width;
  }
  AudioNorm norm;
  for (int j = 0; j < cols; ++j) {
    const double m = sum[j / width] / std::max(1.0, n);
    const double var = std::max(0.0, sq[j / width] / std::max(1.0, n) - m * m);
    norm.mean.push_back(static_cast<float>(m));
    norm.std.push_back(static_cast<float>(std::max(1e-6, std::sqrt(var))));
  }
  return norm;
}

std::vector<GenWindow> make_gen_windows(const GenDataset& set, int tokens, int stride) {
  if (tokens < 1 || stride < 1) throw std::invalid_argument("make_gen_windows: tokens and stride must be >= 1");
  std::vector<GenWindow> w;
  for (size_t c = 0; c < set.clips.size(); ++c) {
    for (int s = 0; s + tokens <= set.clips[c].tokens(); s += stride) w.push_back({static_cast<int>(c), s});
  }
  return w;
}

}  // namespace sh::nn
