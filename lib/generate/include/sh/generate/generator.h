// Speech to full-body motion, window by window (torch-free interface).
//
// A Generator is a loaded train-gen run: the denoiser and the frozen tokenizer beside it. It is
// read-only once loaded. A Stream is one utterance's working state: it takes 16 kHz audio as it
// arrives and gives motion as soon as a window can be made:
//   window i covers motion frames [i hop, i hop + W) (W = 128, hop = 112 by default); its first
//   h = 4 latent tokens are the seed, the last h tokens of window i-1 (for window 0: the latents
//   of the train-mean pose, a neutral start); one-step sampling z0 = eps - u(eps, t=1, r=0, c)
//   with the history clamped to the seed; the new tokens join one latent stream, as the
//   reference concatenates them;
//   the stream goes through the RVQ decoders as it grows (nn::LatentDecoder): each window's new
//   tokens are decoded once, and a frame comes out when the decoders' receptive field for it is
//   in (the last tokens wait for the next window), so the frames equal one decode of the whole
//   stream (within int8 rounding for precision "int8") and meet without a seam;
//   a window is made once its audio plus a look-ahead of `lookahead_frames` has arrived (the
//   onset envelope needs ~64 ms after a frame).
// Audio features of a window are computed from its own samples with a margin on either side, and
// the whole-clip call runs the same stream, so the two ways give the same motion exactly.
// Deterministic for (model, audio, options): window i's noise comes from (seed, i).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/motion/types.h"

namespace sh::generate {

// On models/demo this makes one sentence's motion follow each of the 8 emotion labels
// (docs/generation.md, "Emotion guidance").
inline constexpr double kDefaultEmotionGuidance = 1.0;

struct GenerateOptions {
  std::string emotion = "neutral";  // a BEAT2 emotion name, or "unknown"
  int speaker = -1;                 // BEAT2 speaker id (1-30), -1 unknown
  double cfg = 1.8;                 // guidance scale (the paper's 1.8)
  double t_min = 0.0, t_max = 1.0;  // guidance interval (an imf model takes it as input)
  // Emotion guidance (nn::SampleOptions): the label steers against the emotion the speech itself
  // implies. Unset: kDefaultEmotionGuidance for a model trained with the affective condition, 0
  // for one without (an explicit non-zero value is refused for such a model).
  std::optional<double> emotion_guidance;
  std::string method = "onestep";   // onestep | meanflow_steps | shortcut | euler | arkode (flow.h)
  int steps = 1;                    // for the multi-step methods
  uint64_t seed = 0;
  int hop_frames = 0;               // 0: window - seed span (112 for the paper's 128-frame windows)
  int lookahead_frames = 15;        // audio needed past a window's end before it is made
  // A window's first new tokens cross-faded from the last seed token: new token k (0-based) of
  // the first B keeps ((k + 1) / (B + 1))^2 of itself and takes the rest from the seed's last
  // token, so a jump between the seed and what the denoiser made of it is spread over B + 1
  // token steps instead of one frame step. Only new tokens, before they reach the decoders, are
  // changed: the decoded stream stays one decode of the whole latent sequence. 0: none. 2 by default
  // (keeping 1/9 and 4/9): on models/demo's 10-minute stream every join is below the other
  // steps' 99th percentile for neutral, anger, happiness and sadness, with the mean speed of the
  // other steps unchanged; the linear ramp (1/3, 2/3) left one join of 160 above it and needed
  // 5 tokens, which cost 0.037 of BC (docs/generation.md).
  int seam_blend_tokens = 2;
};

// A chunk of final motion frames (not aligned with the windows: see above).
struct MotionWindow {
  int64_t first_frame = 0;       // global index of frames.row(0)
  motion::RowMatrixXd frames;    // final 333-d frames (raw, not normalised)
};

struct StreamStats {
  int windows = 0;
  int nfe = 0;
  double features_s = 0, denoise_s = 0, decode_s = 0;
};

class Generator {
 public:
  // `run`: a train-gen run folder (checkpoint.pt and rvq.pt). sh::Error naming the file.
  // precision (sh/nn/precision.h): "fp32" (the default) is exact to the trained model; "bf16"
  // runs the denoiser and the RVQ decoders in bfloat16 (CPUs with AVX-512; fastest with
  // AVX512_BF16); "int8" runs their products in int8 (the fastest on AVX2-only CPUs), both at
  // the accuracy docs/generation.md measures. sh::Error("--precision") for an unknown name or
  // one this CPU cannot run, naming the missing features, before any file is read.
  static Generator load(const std::filesystem::path& run, const std::string& device = "cpu",
                        const std::string& precision = "fp32");
  Generator(Generator&&) noexcept;
  Generator& operator=(Generator&&) noexcept;
  ~Generator();

  int window_frames() const;
  int seed_frames() const;
  int64_t step() const;
  std::vector<std::string> emotions() const;  // the names an emotion option accepts
  int num_speakers() const;                   // valid speaker ids: 1 .. num_speakers - 1, or -1
  nlohmann::json describe() const;            // config, step, parameters, tokenizer, precision
  // sh::Error("--emotion"/"--speaker": ...) naming the valid values.
  void check(const GenerateOptions& options) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit Generator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class Stream {
 public:
  Stream(const Generator& generator, const GenerateOptions& options);  // check()s the options
  Stream(Stream&&) noexcept;
  ~Stream();
  void push_audio(const float* samples, size_t count);  // 16 kHz mono
  std::vector<MotionWindow> pull();                       // every window the audio allows now
  std::vector<MotionWindow> finish();                     // end of speech: the rest, up to its last frame
  int64_t frames_out() const;
  const StreamStats& stats() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

struct ClipResult {
  motion::RowMatrixXd frames;  // T x 333, T = the audio's motion frame count
  StreamStats stats;
  double seconds = 0;
};
// The whole utterance at once: a Stream fed everything, then finished.
ClipResult generate_clip(const Generator& generator, const std::vector<float>& samples_16k,
                         const GenerateOptions& options);

// The seam cross-fade on one part's latents: rows [first, first + B) of `tokens` (B clipped to
// the rows there are) move toward `last`, row first + k keeping ((k + 1) / (B + 1))^2 of itself.
void blend_seam_tokens(Eigen::Ref<motion::RowMatrixXf> tokens, int first, const Eigen::RowVectorXf& last, int B);

}  // namespace sh::generate
