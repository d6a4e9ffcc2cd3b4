// The clip/window dataset: split selection, labels, statistics on the train split, windows,
// seeded order (the same for a seed, resumable at any batch), balanced emotions, and the
// worker-thread loader giving exactly what a single thread gives.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/datasets/clips.h"
#include "sh/motion/frame333.h"
#include "sh/testing/testing.h"

namespace sh::datasets {
namespace {
namespace fs = std::filesystem;

// Smooth motion: every joint swings on its own sine, the root walks along x.
motion::Clip wave_clip(int frames, double phase) {
  motion::Clip c;
  c.poses = motion::RowMatrixXd::Zero(frames, 165);
  c.trans = motion::RowMatrixXd::Zero(frames, 3);
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < 165; ++k) c.poses(t, k) = 0.3 * std::sin(0.05 * t * (1 + k % 7) + phase + k);
    c.trans.row(t) << 0.01 * t, 1.0 + 0.02 * std::sin(0.1 * t), phase;
  }
  c.betas = Eigen::VectorXd::Zero(300);
  return c;
}

// smplxflame_30/ with 5 clips of speaker 2 and 1 of speaker 3; csv: 4 train, 2 test.
fs::path make_folder(const std::string& name) {
  const fs::path root = sh::testing::temp_dir(name);
  const std::vector<std::pair<std::string, std::string>> clips = {
      {"2_scott_0_1_1", "test"},    {"2_scott_0_17_17", "train"}, {"2_scott_0_66_66", "train"},
      {"2_scott_0_74_74", "train"}, {"2_scott_0_65_65", "test"},  {"3_solomon_0_18_18", "train"}};
  std::string csv = "id,type\n";
  int i = 0;
  for (const auto& [id, split] : clips) {
    write_beat2_npz(root / "smplxflame_30" / (id + ".npz"), wave_clip(40 + 10 * i, 0.5 * i));
    csv += id + "," + split + "\n";
    ++i;
  }
  std::ofstream(root / "train_test_split.csv") << csv;
  return root;
}

TEST(ClipSet, TakesTheRequestedSplitWithLabels) {
  const fs::path root = make_folder("clips_split");
  const ClipSet train = load_clip_set(root);
  ASSERT_EQ(train.clips.size(), 4u);
  std::map<std::string, const ClipFrames*> by_id;
  for (const auto& c : train.clips) by_id[c.id] = &c;
  ASSERT_TRUE(by_id.count("2_scott_0_66_66"));
  EXPECT_EQ(by_id["2_scott_0_66_66"]->emotion, 1);  // happiness
  EXPECT_EQ(by_id["2_scott_0_74_74"]->emotion, 2);  // anger
  EXPECT_EQ(by_id["3_solomon_0_18_18"]->speaker, 3);
  EXPECT_EQ(by_id["2_scott_0_17_17"]->frames.cols(), motion::kFrameDims);
  EXPECT_EQ(by_id["2_scott_0_17_17"]->length(), 50);
  EXPECT_TRUE(train.warnings.empty());

  ClipSetOptions test_options;
  test_options.splits = {"test"};
  test_options.threads = 3;
  const ClipSet test = load_clip_set(root, test_options);
  ASSERT_EQ(test.clips.size(), 2u);
  for (const auto& c : test.clips) EXPECT_EQ(c.split, "test");

  ClipSetOptions speaker3;
  speaker3.speakers = {3};
  EXPECT_EQ(load_clip_set(root, speaker3).clips.size(), 1u);
  ClipSetOptions none;
  none.splits = {"val"};
  try {
    load_clip_set(root, none);
    FAIL() << "no val clips: expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.path(), root.string());
    EXPECT_NE(e.problem().find("val"), std::string::npos) << e.problem();
  }
}

TEST(ClipSet, ParallelReadingGivesTheSameFramesAndTheFramesMatchTheEncoder) {
  const fs::path root = make_folder("clips_parallel");
  ClipSetOptions one, many;
  one.splits = many.splits = {"all"};
  many.threads = 4;
  const ClipSet a = load_clip_set(root, one), b = load_clip_set(root, many);
  ASSERT_EQ(a.clips.size(), 6u);
  ASSERT_EQ(b.clips.size(), 6u);
  for (size_t i = 0; i < a.clips.size(); ++i) {
    EXPECT_EQ(a.clips[i].id, b.clips[i].id);
    EXPECT_EQ(a.clips[i].frames, b.clips[i].frames);
  }
  const motion::Clip src = read_beat2_npz(root / "smplxflame_30" / (a.clips[1].id + ".npz"));
  const motion::RowMatrixXf expect = motion::encode_frames(src.poses, src.trans).cast<float>();
  EXPECT_EQ(a.clips[1].frames, expect);
  EXPECT_DOUBLE_EQ(a.clips[1].origin_xz.x(), src.trans(0, 0));
}

TEST(ClipSet, FolderWithoutCsvCountsEverythingAsTrain) {
  const fs::path root = sh::testing::temp_dir("clips_flat");
  write_beat2_npz(root / "2_scott_0_1_1.npz", wave_clip(30, 0));
  write_beat2_npz(root / "2_scott_0_2_2.npz", wave_clip(31, 1));
  const ClipSet set = load_clip_set(root);
  EXPECT_EQ(set.clips.size(), 2u);
  ASSERT_EQ(set.warnings.size(), 1u);
  EXPECT_NE(set.warnings[0].find("train_test_split.csv"), std::string::npos);
}

TEST(ClipSet, StatisticsAreThoseOfTheTrainFramesOnly) {
  const fs::path root = make_folder("clips_stats");
  const ClipSet train = load_clip_set(root);
  const motion::NormStats s = compute_clip_stats(train);
  ASSERT_EQ(s.dims(), motion::kFrameDims);
  // Direct: stack the train frames and compute mean / population std.
  motion::RowMatrixXd all(train.total_frames(), motion::kFrameDims);
  int r = 0;
  for (const auto& c : train.clips) {
    all.middleRows(r, c.length()) = c.frames.cast<double>();
    r += c.length();
  }
  const Eigen::VectorXd mean = all.colwise().mean().transpose();
  const Eigen::VectorXd var = (all.rowwise() - mean.transpose()).array().square().colwise().mean().transpose();
  EXPECT_LT((s.mean - mean).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((s.std - var.cwiseSqrt().cwiseMax(1e-8)).cwiseAbs().maxCoeff(), 1e-9);
  // The test clips move differently, so statistics over everything differ.
  ClipSetOptions all_options;
  all_options.splits = {"all"};
  EXPECT_GT((compute_clip_stats(load_clip_set(root, all_options)).mean - s.mean).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Windows, StrideAndLength) {
  ClipSet set;
  set.clips.resize(3);
  set.clips[0].frames.resize(10, 333);
  set.clips[1].frames.resize(4, 333);
  set.clips[2].frames.resize(8, 333);
  const auto w = make_windows(set, 8, 2);
  // clip 0: starts 0, 2; clip 1: none; clip 2: start 0.
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[1].clip, 0);
  EXPECT_EQ(w[1].start, 2);
  EXPECT_EQ(w[2].clip, 2);
  EXPECT_THROW(make_windows(set, 0, 1), std::invalid_argument);
}

TEST(Sampler, SeededPermutationsThatResumeAtAnyBatch) {
  const std::vector<int> emotions(37, 0);
  const WindowSampler a(emotions, {7, true, false}), b(emotions, {7, true, false}), c(emotions, {8, true, false});
  const auto e0 = a.epoch(0);
  EXPECT_EQ(std::set<int>(e0.begin(), e0.end()).size(), 37u);  // a permutation
  EXPECT_EQ(e0, b.epoch(0));
  EXPECT_NE(e0, c.epoch(0));
  EXPECT_NE(e0, a.epoch(1));
  // The stream of batches of 5 is epoch 0 then epoch 1 ... regardless of where one starts.
  std::vector<int> stream = a.epoch(0);
  const auto e1 = a.epoch(1);
  stream.insert(stream.end(), e1.begin(), e1.end());
  for (int k = 0; k < 14; ++k) {
    const auto batch = b.batch(k, 5);
    ASSERT_EQ(batch.size(), 5u);
    for (int i = 0; i < 5; ++i) EXPECT_EQ(batch[i], stream[k * 5 + i]) << "batch " << k;
  }
  const WindowSampler ordered(emotions, {7, false, false});
  EXPECT_EQ(ordered.batch(1, 3), (std::vector<int>{3, 4, 5}));
}

TEST(Sampler, BalancedEmotionsAreDrawnEvenly) {
  // 90 neutral windows, 10 anger windows.
  std::vector<int> emotions(100, 0);
  for (int i = 90; i < 100; ++i) emotions[i] = 2;
  const WindowSampler plain(emotions, {1, true, false}), balanced(emotions, {1, true, true});
  int anger_plain = 0, anger_balanced = 0;
  for (int e = 0; e < 20; ++e) {
    for (int i : plain.epoch(e)) anger_plain += emotions[i] == 2;
    for (int i : balanced.epoch(e)) anger_balanced += emotions[i] == 2;
  }
  EXPECT_EQ(anger_plain, 200);  // 10 per epoch
  EXPECT_NEAR(anger_balanced / 2000.0, 0.5, 0.05);
}

TEST(Loader, WorkerThreadsGiveTheSingleThreadBatchesInOrderFromAnyStart) {
  const fs::path root = make_folder("clips_loader");
  const ClipSet set = load_clip_set(root);
  const motion::NormStats stats = compute_clip_stats(set);
  const auto windows = make_windows(set, 16, 4);
  std::vector<int> emotions;
  for (const auto& w : windows) emotions.push_back(set.clips[w.clip].emotion);
  const WindowSampler sampler(emotions, {3, true, false});
  BatchLoader::Options o;
  o.batch_size = 6;
  o.length = 16;
  o.workers = 3;
  o.prefetch = 3;
  std::vector<WindowBatch> full;
  {
    BatchLoader loader(set, windows, sampler, &stats, o);
    for (int k = 0; k < 12; ++k) full.push_back(loader.next());
  }
  for (int k = 0; k < 12; ++k) {
    const WindowBatch direct = make_batch(set, windows, sampler.batch(k, 6), 16, &stats);
    EXPECT_EQ(full[k].index, k);
    EXPECT_EQ(full[k].data, direct.data) << "batch " << k;
    EXPECT_EQ(full[k].emotions, direct.emotions);
  }
  o.first_batch = 7;
  BatchLoader resumed(set, windows, sampler, &stats, o);
  for (int k = 7; k < 12; ++k) EXPECT_EQ(resumed.next().data, full[k].data) << "batch " << k;
  // Normalised values: window 0 of clip 0, frame 0, column 5.
  const WindowBatch one = make_batch(set, windows, {0}, 16, &stats);
  const float expect = static_cast<float>((set.clips[0].frames(0, 5) - stats.mean[5]) / stats.std[5]);
  EXPECT_NEAR(one.data[5], expect, 1e-5);
  EXPECT_EQ(one.dims, 333);
}

TEST(ClipSet, RealBeat2Clip) {
  SH_REQUIRE_SHARED(npz, "beat2-sample/2_scott_0_1_1.npz");
  const fs::path root = sh::testing::temp_dir("clips_real");
  fs::create_symlink(npz, root / "2_scott_0_1_1.npz");
  const ClipSet set = load_clip_set(root);
  ASSERT_EQ(set.clips.size(), 1u);
  EXPECT_EQ(set.clips[0].length(), 1906);
  EXPECT_EQ(set.clips[0].speaker, 2);
  EXPECT_EQ(set.clips[0].emotion, 0);
  const motion::NormStats s = compute_clip_stats(set);
  // The root height is about 1.3 m above the model origin's floor in BEAT2.
  EXPECT_GT(s.mean[331], 0.5);
  EXPECT_LT(s.mean[331], 1.5);
  EXPECT_EQ(make_windows(set, 64, 20).size(), size_t((1906 - 64) / 20 + 1));
}

}  // namespace
}  // namespace sh::datasets
