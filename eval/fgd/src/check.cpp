#include "sh/fgd/check.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include "sh/core/error.h"
#include "sh/datasets/clips.h"
#include "sh/eval/frechet.h"
#include "sh/motion/frame333.h"
#include "sh/motion/rotation.h"
#include "sh/motion/stack.h"

namespace sh::fgd {

namespace {

constexpr int kJoints = motion::kRotDims / 6;

std::vector<datasets::ClipFrames> usable(datasets::ClipSet set) {
  std::vector<datasets::ClipFrames> out;
  for (auto& c : set.clips) {
    if (c.length() >= 16) out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

double OrderingCheck::margin() const {
  if (!(held_out > 0.0)) return 0.0;
  return std::min({mean_pose, shuffled, noise}) / held_out;
}

nlohmann::json OrderingCheck::to_json() const {
  return {{"held_out", held_out}, {"mean_pose", mean_pose}, {"shuffled", shuffled}, {"noise", noise},
          {"margin", margin()}, {"reference_features", reference_features}, {"test_features", test_features},
          {"reference_clips", reference_clips}, {"test_clips", test_clips}};
}

motion::RowMatrixXf mean_frame(const motion::RowMatrixXf& frames) {
  if (frames.rows() < 1 || frames.cols() != motion::kFrameDims) {
    throw std::invalid_argument("mean_frame: needs N >= 1 frames of 333 columns");
  }
  motion::RowMatrixXf m = frames.cast<double>().colwise().mean().cast<float>();
  for (int j = 0; j < kJoints; ++j) {
    motion::Vector6d d = m.block(0, 6 * j, 1, 6).transpose().cast<double>();
    m.block(0, 6 * j, 1, 6) = motion::matrix_to_6d(motion::sixd_to_matrix(d)).transpose().cast<float>();
  }
  return m;
}

motion::RowMatrixXf shuffle_frames(const motion::RowMatrixXf& frames, std::mt19937_64& rng) {
  std::vector<Eigen::Index> order(static_cast<size_t>(frames.rows()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::shuffle(order.begin(), order.end(), rng);
  motion::RowMatrixXf out(frames.rows(), frames.cols());
  for (Eigen::Index i = 0; i < frames.rows(); ++i) out.row(i) = frames.row(order[static_cast<size_t>(i)]);
  return out;
}

motion::RowMatrixXf add_rotation_noise(const motion::RowMatrixXf& frames, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, sigma);
  motion::RowMatrixXf out = frames;
  const Eigen::Index cols = std::min<Eigen::Index>(frames.cols(), motion::kRotDims);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    for (Eigen::Index c = 0; c < cols; ++c) out(i, c) += static_cast<float>(g(rng));
  }
  return out;
}

OrderingCheck check_ordering(const FgdExtractor& fx, const std::filesystem::path& data,
                             const OrderingCheckOptions& o) {
  auto load = [&](const std::vector<std::string>& splits) {
    datasets::ClipSetOptions so;
    so.splits = splits;
    so.threads = o.workers;
    std::vector<datasets::ClipFrames> clips = usable(datasets::load_clip_set(data, so));
    if (clips.empty()) throw Error(data.string(), "no clip of at least 16 frames in split " + splits.front());
    return clips;
  };
  const std::vector<datasets::ClipFrames> reference = load(o.reference_splits);
  const std::vector<datasets::ClipFrames> test = load(o.test_splits);

  std::vector<motion::RowMatrixXd> ref_features;
  Eigen::Index ref_rows = 0;
  for (const auto& c : reference) {
    ref_features.push_back(fx.features(c.frames));
    ref_rows += c.frames.rows();
  }
  motion::RowMatrixXf all(ref_rows, motion::kFrameDims);
  ref_rows = 0;
  for (const auto& c : reference) {
    all.middleRows(ref_rows, c.frames.rows()) = c.frames;
    ref_rows += c.frames.rows();
  }
  const motion::RowMatrixXf still = mean_frame(all);

  std::mt19937_64 rng(o.seed);
  std::vector<motion::RowMatrixXd> held, mean_pose, shuffled, noise;
  for (const auto& c : test) {
    held.push_back(fx.features(c.frames));
    motion::RowMatrixXf m(c.frames.rows(), c.frames.cols());
    m.rowwise() = still.row(0);
    mean_pose.push_back(fx.features(m));
    shuffled.push_back(fx.features(shuffle_frames(c.frames, rng)));
    noise.push_back(fx.features(add_rotation_noise(c.frames, o.noise_sigma, rng)));
  }
  const auto stack = [](const std::vector<motion::RowMatrixXd>& parts) {
    return motion::stack_rows(parts, parts.front().cols());
  };
  const motion::RowMatrixXd gt = stack(ref_features);
  OrderingCheck r;
  r.reference_clips = static_cast<int>(reference.size());
  r.test_clips = static_cast<int>(test.size());
  r.reference_features = gt.rows();
  const motion::RowMatrixXd held_out = stack(held);
  r.test_features = held_out.rows();
  r.held_out = eval::frechet_distance(gt, held_out);
  r.mean_pose = eval::frechet_distance(gt, stack(mean_pose));
  r.shuffled = eval::frechet_distance(gt, stack(shuffled));
  r.noise = eval::frechet_distance(gt, stack(noise));
  return r;
}

}  // namespace sh::fgd
