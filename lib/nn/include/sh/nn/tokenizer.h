// A trained part-wise RVQ-VAE behind a torch-free interface: 333-d motion frames to latents and
// codes and back, plus the reconstruction measures (rotation error, joint position error
// through FK, codebook usage and perplexity).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sh/body/model.h"
#include "sh/datasets/clips.h"
#include "sh/motion/normalize.h"
#include "sh/motion/parts.h"
#include "sh/motion/types.h"
#include "sh/nn/rvq_config.h"

namespace sh::nn {

using CodeMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct PartTokens {
  motion::Part part = motion::Part::kUpper;
  motion::RowMatrixXf latent;  // T' x code_dim: encoder output / s_vq (what the generator sees)
  CodeMatrix codes;            // T' x num_quantizers
};

struct Encoded {
  int frames = 0;  // original frame count (T' = ceil(frames / 4))
  std::vector<PartTokens> parts;
  const PartTokens* find(motion::Part part) const;
};

class RvqTokenizer;

// The latent stream of a generator decoded as it grows (nn::DecoderStream for each part): push
// the next tokens, get the frames whose decoders' receptive field is complete; finish() gives
// the rest (none if nothing was pushed). All the frames together equal decode() of the whole
// latent sequence (from latents, other columns the train mean; loaded in int8, within int8
// rounding: the activations are quantised per chunk). The tokenizer must outlive it.
class LatentDecoder {
 public:
  explicit LatentDecoder(const RvqTokenizer& tokenizer);
  LatentDecoder(LatentDecoder&&) noexcept;
  ~LatentDecoder();
  // n x (parts x code_dim) latents, the parts side by side in RvqTokenizer::parts() order ->
  // raw m x 333 frames (m >= 0).
  motion::RowMatrixXd push(const motion::RowMatrixXf& latents);
  motion::RowMatrixXd finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// torch's intra-op thread count for this process (libtorch defaults to 1 on these machines).
void set_torch_threads(int threads);

class RvqTokenizer {
 public:
  // sh::Error naming the file for a missing, corrupt or mismatched checkpoint. precision: "fp32",
  // "bf16" to run the networks in bfloat16, or "int8" to run the decoders' convolutions in int8
  // (inputs and outputs stay float; sh/nn/precision.h says where each runs, docs/generation.md
  // what it costs in accuracy and saves in time). sh::Error("--precision") where it cannot run.
  static RvqTokenizer load(const std::filesystem::path& checkpoint, const std::string& device = "cpu",
                           const std::string& precision = "fp32");
  RvqTokenizer(RvqTokenizer&&) noexcept;
  RvqTokenizer& operator=(RvqTokenizer&&) noexcept;
  ~RvqTokenizer();

  const RvqConfig& config() const;
  const motion::NormStats& stats() const;  // 333-d, of the train split
  int64_t step() const;
  // How many latent tokens on either side of a token reach its decoded frames (the decoder's
  // receptive radius, rounded up): a LatentDecoder holds a token's frames back until this many
  // tokens after it are in.
  int decoder_radius_tokens() const;
  std::vector<motion::Part> parts() const;  // the parts this checkpoint has models for

  // Raw (not normalised) T x 333 frames; T is padded to a multiple of 4 by repeating the last
  // frame and the padding is dropped again on decode.
  Encoded encode(const motion::RowMatrixXd& frames) const;
  // Back to raw T x 333 frames, from the codes (exact codebook sums) or from the latents
  // (re-quantised, as the generator's output is). Columns of parts the model lacks, jaw and
  // eyes come from `base` (T x 333) if given, else from the train mean.
  motion::RowMatrixXd decode(const Encoded& tokens, bool from_latents = false,
                             const motion::RowMatrixXd* base = nullptr) const;
  // encode then decode from codes, with `frames` as the base.
  motion::RowMatrixXd reconstruct(const motion::RowMatrixXd& frames) const;

 private:
  friend class LatentDecoder;
  struct Impl;
  explicit RvqTokenizer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Per part {"rot_deg", "joint_mm", "joint_mm_root_relative"} and "all" (the same and "root_mm"):
// rotation error
// = mean geodesic angle over the part's joints and frames; joint error = mean distance of the
// part's joints through FK with only that part taken from `recon` (the rest from `truth`), so
// each part is judged on its own; "all" takes every part from `recon`. Root-relative errors
// subtract each frame's pelvis position first: the root translation is integrated from
// per-frame steps, so over a long clip its drift dominates the plain joint error. Both T x 333.
nlohmann::json reconstruction_errors(const motion::RowMatrixXd& truth, const motion::RowMatrixXd& recon,
                                     const Eigen::VectorXd& betas, const Eigen::Vector2d& origin_xz,
                                     const body::BodyModel& body);
// Per part, per stage: {"usage": distinct codes / codebook size, "perplexity": exp(entropy)}.
nlohmann::json codebook_stats(const Encoded& tokens, int codebook_size);

// Over every clip of a set (frame-weighted means): the model's reconstruction errors, the
// same errors of the mean-pose baseline (every frame = the train mean), their ratio, and the
// codebook statistics over all clips.
nlohmann::json evaluate_reconstruction(const RvqTokenizer& tokenizer, const datasets::ClipSet& set,
                                       const body::BodyModel& body);

}  // namespace sh::nn
