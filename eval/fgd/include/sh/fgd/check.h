// Does an FGD extractor order motion as FGD should? Ground truth of a reference split against
// held-out ground truth must score far lower than against degraded versions of that held-out
// motion that keep some of its statistics and lose the rest:
//   mean pose  the reference split's mean frame, held still, as long as each held-out clip
//              (keeps the average posture, loses all motion);
//   shuffled   each held-out clip's own frames in random order (keeps every pose and the pose
//              distribution, loses time);
//   noise      each held-out clip plus independent Gaussian noise on every 6D component of every
//              frame (keeps the motion, adds jitter).
// An extractor whose features are dominated by the static pose scores the mean pose and the
// shuffled frames as close as real motion; train-fgd runs this check after training.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sh/fgd/extractor.h"
#include "sh/motion/types.h"

namespace sh::fgd {

struct OrderingCheckOptions {
  std::vector<std::string> reference_splits{"train"};
  std::vector<std::string> test_splits{"test"};
  double noise_sigma = 0.1;  // on the 6D components (unit-vector rows), about 0.1 rad of jitter
  uint64_t seed = 1;
  int workers = 1;  // clip reading threads
};

struct OrderingCheck {
  // Raw FGD of the reference split's features against each set's.
  double held_out = 0.0, mean_pose = 0.0, shuffled = 0.0, noise = 0.0;
  int64_t reference_features = 0, test_features = 0;
  int reference_clips = 0, test_clips = 0;
  // The smallest of mean_pose / held_out, shuffled / held_out, noise / held_out.
  double margin() const;
  nlohmann::json to_json() const;
};

// sh::Error naming the folder when either side has no clip of at least 16 frames.
OrderingCheck check_ordering(const FgdExtractor& extractor, const std::filesystem::path& data,
                             const OrderingCheckOptions& options = {});

// The degraded motions, T x 333 frames in and out (exposed for tests).
// The mean of N x 333 frames with each joint's 6D re-orthonormalised (Gram-Schmidt on its rows),
// so it is a valid pose.
motion::RowMatrixXf mean_frame(const motion::RowMatrixXf& frames);
motion::RowMatrixXf shuffle_frames(const motion::RowMatrixXf& frames, std::mt19937_64& rng);
motion::RowMatrixXf add_rotation_noise(const motion::RowMatrixXf& frames, double sigma, std::mt19937_64& rng);

}  // namespace sh::fgd
