// The FGD extractor: the skeleton graph and its pooling, the masked convolutions, training that
// learns and resumes exactly, features that order motion sets as FGD should, clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>

#include <torch/torch.h>

#include "model.h"
#include "sh/datasets/beat2.h"
#include "sh/eval/frechet.h"
#include "sh/fgd/check.h"
#include "sh/fgd/extractor.h"
#include "sh/fgd/skeleton.h"
#include "sh/motion/frame333.h"
#include "sh/motion/stack.h"
#include "sh/nn/checkpoint.h"
#include "sh/synthetic/corpus.h"
#include "sh/testing/testing.h"

namespace fs = std::filesystem;
using sh::motion::RowMatrixXd;
using sh::motion::RowMatrixXf;

TEST(FgdSkeleton, PoolsFiftyFiveEdgesTo35Then20) {
  sh::fgd::Skeleton s = sh::fgd::smplx_skeleton();
  EXPECT_EQ(s.num_edges(), 55);
  std::vector<int> counts{55};
  for (int i = 0; i < 3; ++i) {
    const sh::fgd::Pooling p = sh::fgd::pool_skeleton(s);
    // Every input edge lands in exactly one group.
    std::vector<int> seen(s.num_edges(), 0);
    for (const auto& g : p.groups)
      for (int e : g) ++seen[e];
    for (int e = 0; e < s.num_edges(); ++e) EXPECT_EQ(seen[e], 1) << "edge " << e << " pool " << i;
    s = p.pooled;
    counts.push_back(s.num_edges());
  }
  EXPECT_EQ(counts, (std::vector<int>{55, 35, 20, 20}));
  // Radius 2 on the bone chain: the left elbow's edge (16 -> 18) sees the shoulder, collar,
  // wrist and the finger roots, not the spine's lower edges.
  const auto n = sh::fgd::edge_neighbours(sh::fgd::smplx_skeleton(), 2);
  const auto& elbow = n[18];
  EXPECT_TRUE(std::count(elbow.begin(), elbow.end(), 18));
  EXPECT_TRUE(std::count(elbow.begin(), elbow.end(), 16));
  EXPECT_TRUE(std::count(elbow.begin(), elbow.end(), 20));
  EXPECT_FALSE(std::count(elbow.begin(), elbow.end(), 3));
  EXPECT_FALSE(std::count(elbow.begin(), elbow.end(), 4));
}

TEST(FgdModel, ShapesAndTheConvolutionMask) {
  torch::manual_seed(0);
  sh::fgd::MotionAutoencoder ae;
  const torch::Tensor x = torch::randn({2, 330, 64});
  const torch::Tensor z = ae->encoder->forward(x);
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{2, 240, 4}));
  EXPECT_EQ(ae->decoder->forward(z).sizes(), (std::vector<int64_t>{2, 330, 64}));
  // First layer's residual conv: output edge 18 (left elbow) must not read input edge 4 (left
  // knee), more than 2 edge steps away.
  auto& layer = *ae->encoder->layers[0]->as<sh::fgd::SkeletonResidualImpl>();
  torch::NoGradGuard g;
  torch::Tensor a = torch::randn({1, 330, 32});
  torch::Tensor b = a.clone();
  b.slice(1, 4 * 6, 5 * 6) += 5.0;
  const torch::Tensor ya = layer.residual->forward(a), yb = layer.residual->forward(b);
  EXPECT_EQ((ya.slice(1, 18 * 6, 19 * 6) - yb.slice(1, 18 * 6, 19 * 6)).abs().max().item<double>(), 0.0);
  EXPECT_GT((ya.slice(1, 4 * 6, 5 * 6) - yb.slice(1, 4 * 6, 5 * 6)).abs().max().item<double>(), 0.0);
  // Identical rotations: zero geodesic error.
  torch::Tensor geo;
  const torch::Tensor frames = torch::randn({1, 330, 16});
  sh::fgd::reconstruction_loss(frames, frames, &geo);
  EXPECT_LT(geo.item<double>(), 2e-3);  // the clamp at 1 - 1e-6 leaves acos(1 - 1e-6) = 1.4e-3
}

namespace {

fs::path corpus_from_clip(const fs::path& npz, const std::string& name) {
  const fs::path root = sh::testing::temp_dir(name) / "corpus";
  fs::create_directories(root / "smplxflame_30");
  fs::copy_file(npz, root / "smplxflame_30" / npz.filename());
  std::ofstream(root / "train_test_split.csv") << "id,type\n2_scott_0_1_1,train\n";
  return root;
}

sh::fgd::TrainFgdOptions small_run(const fs::path& data, const fs::path& out, int64_t steps) {
  sh::fgd::TrainFgdOptions o;
  o.data = data;
  o.out = out;
  o.batch = 8;
  o.max_steps = steps;
  o.checkpoint_every = 3;
  o.lr = 1e-3;
  o.threads = 1;
  o.show_progress = false;
  return o;
}

}  // namespace

TEST(FgdTrain, ResumesExactlyAfterACrash) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const fs::path data = corpus_from_clip(npz, "fgd_resume");
  const fs::path base = data.parent_path();
  const sh::fgd::TrainFgdResult whole = sh::fgd::train_fgd(small_run(data, base / "whole", 8));
  ASSERT_EQ(whole.losses.size(), 8u);
  sh::fgd::TrainFgdOptions crash = small_run(data, base / "split", 8);
  crash.on_step = [](int64_t step, double) {
    if (step == 5) throw std::runtime_error("simulated crash");
  };
  EXPECT_THROW(sh::fgd::train_fgd(crash), std::runtime_error);  // checkpoint at step 3 survives
  const sh::fgd::TrainFgdResult rest = sh::fgd::train_fgd(small_run(data, base / "split", 8));
  EXPECT_TRUE(rest.resumed);
  EXPECT_EQ(rest.start_step, 3);
  ASSERT_EQ(rest.losses.size(), 5u);
  for (size_t i = 0; i < rest.losses.size(); ++i) EXPECT_DOUBLE_EQ(rest.losses[i], whole.losses[3 + i]) << i;
  // A run asking for other numbers does not silently resume.
  sh::fgd::TrainFgdOptions other = small_run(data, base / "split", 10);
  other.batch = 4;
  EXPECT_SH_ERROR(sh::fgd::train_fgd(other), "checkpoint.pt", "batch");
}

TEST(FgdTrain, FeaturesOrderMotionSetsAsFgdShould) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const fs::path data = corpus_from_clip(npz, "fgd_order");
  sh::fgd::TrainFgdOptions o = small_run(data, data.parent_path() / "run", 80);
  o.checkpoint_every = 40;
  o.lr = 3e-3;
  const sh::fgd::TrainFgdResult r = sh::fgd::train_fgd(o);
  // The data-dependent initialisation starts at the mean pose's loss, so compare the first and
  // the last ten steps rather than expecting the early collapse from random output.
  const double loss_first = std::accumulate(r.losses.begin(), r.losses.begin() + 10, 0.0) / 10;
  const double loss_last = std::accumulate(r.losses.end() - 10, r.losses.end(), 0.0) / 10;
  std::cout << "80 steps: mean loss of the first 10 " << loss_first << ", of the last 10 " << loss_last << ", "
            << r.windows_per_s << " windows/s\n";
  EXPECT_LT(loss_last, 0.9 * loss_first);
  const sh::fgd::FgdExtractor fx = sh::fgd::FgdExtractor::load(data.parent_path() / "run");
  EXPECT_EQ(fx.step(), 80);

  const sh::motion::Clip clip = sh::datasets::read_beat2_npz(npz);
  const RowMatrixXf frames = sh::motion::encode_frames(clip.poses, clip.trans).cast<float>();
  const int half = frames.rows() / 2;
  const RowMatrixXd first = fx.features(RowMatrixXf(frames.topRows(half)));
  const RowMatrixXd second = fx.features(RowMatrixXf(frames.bottomRows(frames.rows() - half)));
  // Mean pose, shuffled time, noise on the rotations.
  RowMatrixXf mean_pose(half, 333), shuffled = frames.bottomRows(frames.rows() - half), noisy = shuffled;
  mean_pose.rowwise() = frames.colwise().mean();
  std::mt19937 rng(1);
  std::vector<int> order(shuffled.rows());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const RowMatrixXf copy = shuffled;
  for (int i = 0; i < shuffled.rows(); ++i) shuffled.row(i) = copy.row(order[i]);
  std::normal_distribution<float> g(0.0f, 0.3f);
  for (int i = 0; i < noisy.size(); ++i) noisy.data()[i] += g(rng);
  const double held_out = sh::eval::frechet_distance(first, second);
  const double vs_mean = sh::eval::frechet_distance(first, fx.features(mean_pose));
  const double vs_shuffled = sh::eval::frechet_distance(first, fx.features(shuffled));
  const double vs_noise = sh::eval::frechet_distance(first, fx.features(noisy));
  std::cout << "FGD against the first half: second half " << held_out << ", mean pose " << vs_mean
            << ", shuffled time " << vs_shuffled << ", noise " << vs_noise << "\n";
  EXPECT_LT(held_out, vs_mean);
  EXPECT_LT(held_out, vs_shuffled);
  EXPECT_LT(held_out, vs_noise);
}

// The degraded motions of the ordering check are what they claim to be.
TEST(FgdCheck, MeanPoseShuffleAndNoiseAreBuiltAsDocumented) {
  std::mt19937_64 rng(3);
  RowMatrixXd poses = RowMatrixXd::Random(40, 165) * 0.8, trans = RowMatrixXd::Random(40, 3);
  const RowMatrixXf frames = sh::motion::encode_frames(poses, trans).cast<float>();
  // Mean frame: a valid 6D per joint (unit, orthogonal rows), close to the plain mean.
  const RowMatrixXf m = sh::fgd::mean_frame(frames);
  ASSERT_EQ(m.rows(), 1);
  ASSERT_EQ(m.cols(), 333);
  const Eigen::RowVectorXf plain = frames.colwise().mean();
  for (int j = 0; j < 55; ++j) {
    const Eigen::Vector3f a = m.block(0, 6 * j, 1, 3).transpose(), b = m.block(0, 6 * j + 3, 1, 3).transpose();
    EXPECT_NEAR(a.norm(), 1.0f, 1e-5f) << j;
    EXPECT_NEAR(b.norm(), 1.0f, 1e-5f) << j;
    EXPECT_NEAR(a.dot(b), 0.0f, 1e-5f) << j;
    // The first row keeps the mean's direction.
    const Eigen::Vector3f pa = plain.segment(6 * j, 3).transpose();
    EXPECT_GT(a.dot(pa.normalized()), 0.999f) << j;
  }
  EXPECT_FLOAT_EQ(m(0, 331), plain(331));  // the height is averaged as is
  // Shuffle: the same rows, another order.
  const RowMatrixXf s = sh::fgd::shuffle_frames(frames, rng);
  ASSERT_EQ(s.rows(), frames.rows());
  int moved = 0;
  std::vector<bool> used(frames.rows(), false);
  for (int i = 0; i < s.rows(); ++i) {
    int found = -1;
    for (int k = 0; k < frames.rows() && found < 0; ++k)
      if (!used[k] && s.row(i) == frames.row(k)) found = k;
    ASSERT_GE(found, 0) << "row " << i << " is not a frame of the clip";
    used[found] = true;
    moved += found != i;
  }
  EXPECT_GT(moved, 30);
  // Noise: on the 330 rotation columns only, with the asked-for spread.
  const RowMatrixXf n = sh::fgd::add_rotation_noise(frames, 0.1, rng);
  EXPECT_EQ(n.rightCols(3), frames.rightCols(3));
  const RowMatrixXf d = n.leftCols(330) - frames.leftCols(330);
  const double sd = std::sqrt(d.cast<double>().array().square().mean());
  EXPECT_NEAR(sd, 0.1, 0.005);
}

// The Must-show of issue 7: on the synthetic corpus, ground truth against held-out ground truth
// is far smaller than ground truth against mean-pose motion, shuffled-time motion or noise, for
// an extractor trained with the default recipe (1000 of its 1500 steps). The corpus is 30
// minutes of 4 speakers: with fewer features the Frechet distance of two samples of the same
// motion is mostly the sampling error of 240-d covariances (an 8-minute corpus: held-out 5.7,
// shuffled 7.0), and an extractor trained on less motion learns little of time (docs/evaluation.md).
TEST(FgdTrain, OrdersTheSyntheticCorpus) {
  const fs::path root = sh::testing::temp_dir("fgd_synthetic");
  sh::synthetic::CorpusOptions c;
  c.out = root / "corpus";
  c.profile = "tiny";
  c.minutes = 30.0;
  c.speakers = 4;
  c.clip_s = 15.0;
  c.seed = 1;
  c.threads = 2;
  sh::synthetic::generate_corpus(c);
  sh::fgd::TrainFgdOptions o;  // the default recipe, shortened
  o.data = c.out;
  o.out = root / "run";
  o.max_steps = 1000;
  o.checkpoint_every = 1000;
  o.show_progress = false;
  const sh::fgd::TrainFgdResult r = sh::fgd::train_fgd(o);
  const sh::fgd::FgdExtractor fx = sh::fgd::FgdExtractor::load(root / "run");
  sh::fgd::OrderingCheckOptions co;
  co.test_splits = {"val", "test"};
  const sh::fgd::OrderingCheck k = sh::fgd::check_ordering(fx, c.out, co);
  std::cout << "synthetic corpus, " << r.end_step << " steps (" << r.windows_per_s << " windows/s), FGD x10^-1 against "
            << k.reference_features << " train features: held-out (" << k.test_features << ") " << 10 * k.held_out
            << ", mean pose " << 10 * k.mean_pose << ", shuffled time " << 10 * k.shuffled << ", noise "
            << 10 * k.noise << "; margin " << k.margin() << "x\n";
  ::testing::Test::RecordProperty("fgd_held_out", std::to_string(k.held_out));
  ::testing::Test::RecordProperty("fgd_margin", std::to_string(k.margin()));
  EXPECT_GT(k.held_out, 0.0);
  EXPECT_GT(k.mean_pose, 20.0 * k.held_out);
  EXPECT_GT(k.shuffled, 3.0 * k.held_out);
  EXPECT_GT(k.noise, 3.0 * k.held_out);
}

TEST(FgdExtractor, BadCheckpointsAreClearErrors) {
  const fs::path dir = sh::testing::temp_dir("fgd_bad");
  EXPECT_SH_ERROR(sh::fgd::FgdExtractor::load(dir / "none.pt"), "none.pt");
  std::ofstream(dir / "junk.pt") << "not a checkpoint";
  EXPECT_SH_ERROR(sh::fgd::FgdExtractor::load(dir / "junk.pt"), "junk.pt");
  // A checkpoint of another format (an RVQ run's) is refused by name.
  sh::nn::Checkpoint other;
  other.meta = {{"format", "socialhumanoid-rvq"}, {"version", 1}};
  other.tensors["x"] = torch::zeros({2});
  sh::nn::save_checkpoint(dir / "rvq.pt", other);
  EXPECT_SH_ERROR(sh::fgd::FgdExtractor::load(dir / "rvq.pt"), "rvq.pt", "socialhumanoid-fgd");
  // The right format with the wrong sizes.
  sh::nn::Checkpoint wrong;
  wrong.meta = {{"format", "socialhumanoid-fgd"}, {"version", 1}};
  wrong.tensors["model.encoder.layers.0.residual.weight"] = torch::zeros({3, 3, 3});
  sh::nn::save_checkpoint(dir / "wrong.pt", wrong);
  EXPECT_SH_ERROR(sh::fgd::FgdExtractor::load(dir / "wrong.pt"), "wrong.pt");
}
