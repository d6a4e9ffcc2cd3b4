// Normalisation statistics on disk: round trip, and every way a stats file can be wrong.
#include <gtest/gtest.h>

#include <cmath>

#include "io_test_util.h"
#include "sh/io/norm_stats.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

motion::NormStats sample_stats(int dims) {
  motion::NormStats s;
  s.mean.resize(dims);
  s.std.resize(dims);
  for (int i = 0; i < dims; ++i) {
    s.mean[i] = std::sin(0.3 * i) * 2.0;
    s.std[i] = 0.05 + 0.01 * i;
  }
  return s;
}

TEST(IoNormStats, RoundTripAsFloat32) {
  const auto dir = sh::testing::temp_dir("norm_round_trip");
  const motion::NormStats s = sample_stats(333);
  save_norm_stats(dir / "stats.npz", s);
  // On disk: float32 'mean' and 'std' of shape (333,).
  const NpzFile npz = read_npz(dir / "stats.npz");
  EXPECT_EQ(npz.at("mean").dtype, DType::kF4);
  EXPECT_EQ(npz.at("std").dtype, DType::kF4);
  EXPECT_EQ(npz.at("mean").shape, std::vector<int64_t>{333});
  const motion::NormStats back = load_norm_stats(dir / "stats.npz");
  ASSERT_EQ(back.dims(), 333);
  for (int i = 0; i < 333; ++i) {
    EXPECT_EQ(back.mean[i], static_cast<double>(static_cast<float>(s.mean[i])));
    EXPECT_EQ(back.std[i], static_cast<double>(static_cast<float>(s.std[i])));
  }
}

TEST(IoNormStats, AcceptsKeepdimsShapeAndFloat64) {
  const auto dir = sh::testing::temp_dir("norm_keepdims");
  NpzMembers m;
  m["mean"] = make_array(std::vector<double>{1, 2, 3}, {1, 3}, DType::kF8);
  m["std"] = make_array(std::vector<double>{0.5, 1, 2}, {1, 3}, DType::kF8);
  write_npz(dir / "s.npz", m);
  const motion::NormStats s = load_norm_stats(dir / "s.npz");
  ASSERT_EQ(s.dims(), 3);
  EXPECT_EQ(s.mean[2], 3);
  EXPECT_EQ(s.std[0], 0.5);
}

void write_stats(const std::filesystem::path& path, const std::vector<double>& mean, const std::vector<double>& std,
                 DType dtype = DType::kF4) {
  NpzMembers m;
  m["mean"] = make_vector(mean, dtype);
  m["std"] = make_vector(std, dtype);
  write_npz(path, m);
}

TEST(IoNormStats, UnequalLengthsAreAnError) {
  const auto dir = sh::testing::temp_dir("norm_lengths");
  write_stats(dir / "s.npz", {1, 2, 3}, {1, 1});
  EXPECT_SH_ERROR(load_norm_stats(dir / "s.npz"), (dir / "s.npz").string() + ": 'mean' has 3 values but 'std' has 2");
}

TEST(IoNormStats, NonPositiveStdIsAnError) {
  const auto dir = sh::testing::temp_dir("norm_std");
  write_stats(dir / "zero.npz", {1, 2, 3}, {1, 0, 1});
  EXPECT_SH_ERROR(load_norm_stats(dir / "zero.npz"), (dir / "zero.npz").string() + ": ", "std[1]");
  write_stats(dir / "neg.npz", {1, 2}, {1, -0.5});
  EXPECT_SH_ERROR(load_norm_stats(dir / "neg.npz"), "std[1]");
  write_stats(dir / "nan.npz", {1, 2}, {std::nan(""), 1});
  EXPECT_SH_ERROR(load_norm_stats(dir / "nan.npz"), "std[0]");
  write_stats(dir / "meaninf.npz", {1, INFINITY}, {1, 1});
  EXPECT_SH_ERROR(load_norm_stats(dir / "meaninf.npz"), "'mean' is not finite at index 1");
  write_stats(dir / "empty.npz", {}, {});
  EXPECT_SH_ERROR(load_norm_stats(dir / "empty.npz"), "empty");
}

TEST(IoNormStats, MissingArrayOrWrongDtypeIsAnError) {
  const auto dir = sh::testing::temp_dir("norm_missing");
  NpzMembers m;
  m["mean"] = make_vector({1, 2});
  write_npz(dir / "m.npz", m);
  EXPECT_SH_ERROR(load_norm_stats(dir / "m.npz"), (dir / "m.npz").string() + ": missing array 'std'");
  write_stats(dir / "int.npz", {1, 2}, {1, 1}, DType::kI4);
  EXPECT_SH_ERROR(load_norm_stats(dir / "int.npz"), (dir / "int.npz").string() + "[mean]: ", "<i4");
  NpzMembers two_d;
  two_d["mean"] = make_array(std::vector<double>(4, 0.0), {2, 2});
  two_d["std"] = make_array(std::vector<double>(4, 1.0), {2, 2});
  write_npz(dir / "2d.npz", two_d);
  EXPECT_SH_ERROR(load_norm_stats(dir / "2d.npz"), "not a vector");
  EXPECT_SH_ERROR(load_norm_stats(dir / "absent.npz"), (dir / "absent.npz").string());
}

TEST(IoNormStats, SavingBadStatsWritesNothing) {
  const auto dir = sh::testing::temp_dir("norm_save_bad");
  motion::NormStats s = sample_stats(4);
  s.std[2] = 0.0;
  EXPECT_SH_ERROR(save_norm_stats(dir / "s.npz", s), (dir / "s.npz").string(), "std[2]");
  s = sample_stats(4);
  s.std[1] = 1e-60;  // positive as a double, zero as float32
  EXPECT_SH_ERROR(save_norm_stats(dir / "s.npz", s), "float32");
  s = sample_stats(4);
  s.mean.resize(3);
  EXPECT_SH_ERROR(save_norm_stats(dir / "s.npz", s), "'mean' has 3 values but 'std' has 4");
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
}

}  // namespace
}  // namespace sh::io
