// Training data of the generator (torch-free): every clip of a BEAT2-layout folder as the
// frozen tokenizer's latents plus the audio features of its speech, cut into token windows.
//
// A clip's latents are the encoder output of the whole clip / s_vq, parts side by side
// ([upper | hands | lower], T' x P*D); its audio is one row of sh/audio/features.h per motion
// frame (T' * 4 rows, [amplitude, onset]), so window k of the latents and window 4k of the audio
// cover the same time. Clips without a wav are skipped with a warning: the generator needs speech.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"
#include "sh/nn/tokenizer.h"

namespace sh::nn {

struct GenClip {
  std::string id;
  std::string split;
  int speaker = -1, emotion = -1;
  motion::RowMatrixXf latents;  // T' x (P * D)
  motion::RowMatrixXf audio;    // (T' * 4) x audio row (frame_features, or sample_features for "wav"), raw
  int tokens() const { return static_cast<int>(latents.rows()); }
};

struct GenDataset {
  std::filesystem::path root;
  std::vector<GenClip> clips;
  std::vector<std::string> warnings;
  int parts = 0, latent_dim = 0, frames_per_token = 4;
};

struct GenDataOptions {
  std::vector<std::string> splits = {"train"};
  std::vector<int> speakers;  // empty = all
  int threads = 2;
  std::string audio_input = "frames";  // DenoiserConfig::audio_input: which features to compute
};

// sh::Error naming the folder when no selected clip has both motion and speech.
GenDataset load_gen_dataset(const std::filesystem::path& dir, const RvqTokenizer& tokenizer,
                            const GenDataOptions& options = {});

// Mean and standard deviation of each column of the audio features over a set (the train
// split: stored with the generator, so it is always fed the scaling it was trained with). With
// channels > 0 the columns are that many equal blocks (sample_features' amplitude x 512 |
// onset x 512) and each block shares its channel's statistics.
struct AudioNorm {
  std::vector<float> mean, std;
};
AudioNorm compute_audio_norm(const GenDataset& set, int channels = 0);

// Windows of `tokens` latent steps, starts 0, stride, 2 stride, ... (in tokens).
struct GenWindow {
  int clip = 0;
  int start = 0;  // token index
};
std::vector<GenWindow> make_gen_windows(const GenDataset& set, int tokens, int stride);

}  // namespace sh::nn
