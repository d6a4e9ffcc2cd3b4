// .npz archives: round trips, the real BEAT2 clip, every kind of bad file, garbage.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "io_test_util.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

NpzMembers sample_members() {
  NpzMembers m;
  std::vector<double> poses(20 * 9);
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i] = std::sin(0.37 * static_cast<double>(i));
  m["poses"] = make_array(poses, {20, 9}, DType::kF4);
  m["trans"] = make_array(std::vector<double>(60, 0.125), {20, 3}, DType::kF8);
  m["ids"] = make_vector({1, 2, 3, -4}, DType::kI8);
  m["mask"] = make_vector({1, 0, 1}, DType::kBool);
  m["rate"] = make_scalar(30, DType::kI4);
  m["model"] = make_string("smplx2020");
  m["bytes"] = make_vector({0, 255, 7}, DType::kU1);
  m["cube"] = make_array(std::vector<double>(24, -1.0), {2, 3, 4}, DType::kI4);
  return m;
}

void expect_same(const NpzMembers& a, const NpzMembers& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [key, array] : a) {
    ASSERT_EQ(b.count(key), 1u) << key;
    const NpyArray& other = b.at(key);
    EXPECT_EQ(other.dtype, array.dtype) << key;
    EXPECT_EQ(other.shape, array.shape) << key;
    EXPECT_EQ(other.item_size, array.item_size) << key;
    EXPECT_EQ(other.data, array.data) << key;
  }
}

TEST(IoNpz, StoredAndDeflatedRoundTrip) {
  const auto dir = sh::testing::temp_dir("npz_round_trip");
  const NpzMembers members = sample_members();
  for (bool compressed : {false, true}) {
    const auto path = dir / (compressed ? "deflated.npz" : "stored.npz");
    write_npz(path, members, compressed);
    const NpzFile npz = read_npz(path);
    EXPECT_EQ(npz.path, path.string());
    EXPECT_TRUE(npz.warnings.empty());
    expect_same(members, npz.members);
    EXPECT_EQ(npz.at("model").to_string(), "smplx2020");
    EXPECT_EQ(npz.at("rate").to_scalar(), 30);
    EXPECT_EQ(npz.at("poses").where, path.string() + "[poses]");
    // A stored member is the .npy bytes verbatim inside the zip; a deflated one is not.
    const std::string raw = test::read_bytes(path);
    const bool verbatim = raw.find(serialize_npy(members.at("poses"))) != std::string::npos;
    EXPECT_EQ(verbatim, !compressed);
  }
  EXPECT_EQ(sh::testing::list_files(dir).size(), 2u);  // no temp files left
}

TEST(IoNpz, DeflateShrinksRepetitiveData) {
  const auto dir = sh::testing::temp_dir("npz_deflate");
  NpzMembers m;
  m["zeros"] = make_array(std::vector<double>(100000, 0.0), {1000, 100}, DType::kF8);
  write_npz(dir / "s.npz", m, false);
  write_npz(dir / "d.npz", m, true);
  const auto stored = std::filesystem::file_size(dir / "s.npz");
  const auto deflated = std::filesystem::file_size(dir / "d.npz");
  EXPECT_GT(stored, 800000u);
  EXPECT_LT(deflated, 10000u);
  expect_same(m, read_npz(dir / "d.npz").members);
}

TEST(IoNpz, SameArraysGiveSameBytes) {
  const auto dir = sh::testing::temp_dir("npz_deterministic");
  write_npz(dir / "a.npz", sample_members());
  write_npz(dir / "b.npz", sample_members());
  EXPECT_EQ(test::read_bytes(dir / "a.npz"), test::read_bytes(dir / "b.npz"));
}

TEST(IoNpz, EmptyArchive) {
  const auto dir = sh::testing::temp_dir("npz_empty");
  write_npz(dir / "e.npz", {});
  EXPECT_EQ(std::filesystem::file_size(dir / "e.npz"), 22u);
  const NpzFile npz = read_npz(dir / "e.npz");
  EXPECT_TRUE(npz.members.empty());
}

TEST(IoNpz, MissingKeyNamesFileAndKey) {
  const auto dir = sh::testing::temp_dir("npz_missing_key");
  write_npz(dir / "a.npz", sample_members());
  const NpzFile npz = read_npz(dir / "a.npz");
  EXPECT_TRUE(npz.has("poses"));
  EXPECT_FALSE(npz.has("betas"));
  EXPECT_SH_ERROR(npz.at("betas"), (dir / "a.npz").string() + ": missing array 'betas'");
}

TEST(IoNpz, OverwriteIsAtomicAndFailedWriteKeepsOldFile) {
  const auto dir = sh::testing::temp_dir("npz_atomic");
  const auto path = dir / "out.npz";
  write_npz(path, sample_members());
  const std::string before = test::read_bytes(path);
  NpzMembers bad = sample_members();
  bad["poses"].data.pop_back();  // data no longer matches the shape
  EXPECT_THROW(write_npz(path, bad), std::invalid_argument);
  EXPECT_EQ(test::read_bytes(path), before);
  EXPECT_THROW(write_npz(path, {{"", make_scalar(1)}}), std::invalid_argument);
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);
  // Writing into a folder that does not exist yet creates it.
  write_npz(dir / "sub" / "deeper" / "x.npz", sample_members());
  EXPECT_EQ(read_npz(dir / "sub" / "deeper" / "x.npz").members.size(), sample_members().size());
}

TEST(IoNpz, ObjectAndNonNpyMembersAreSkippedWithWarnings) {
  const auto dir = sh::testing::temp_dir("npz_object");
  const std::string pickle_npy = [] {
    std::string h = "{'descr': '|O', 'fortran_order': False, 'shape': (), }";
    while ((10 + h.size() + 1) % 64) h.push_back(' ');
    h.push_back('\n');
    std::string out("\x93NUMPY\x01\x00", 8);
    test::put_u16(out, static_cast<uint32_t>(h.size()));
    return out + h + "\x80\x04}\x94.";
  }();
  const std::string good = serialize_npy(make_vector({1, 2, 3}, DType::kF8));
  test::write_bytes(dir / "o.npz", test::make_stored_zip({{"joint2num.npy", pickle_npy},
                                                           {"weights.npy", good},
                                                           {"README.txt", "hello"},
                                                           {"folder/", ""}}));
  const NpzFile npz = read_npz(dir / "o.npz");
  EXPECT_EQ(npz.members.size(), 1u);
  EXPECT_EQ(npz.at("weights").to_doubles(), (std::vector<double>{1, 2, 3}));
  ASSERT_EQ(npz.warnings.size(), 2u);
  EXPECT_NE(npz.warnings[0].find("joint2num"), std::string::npos);
  EXPECT_NE(npz.warnings[0].find("pickled"), std::string::npos);
  EXPECT_NE(npz.warnings[1].find("README.txt"), std::string::npos);
}

TEST(IoNpz, MissingPathIsAnError) {
  const auto dir = sh::testing::temp_dir("npz_missing");
  EXPECT_SH_ERROR(read_npz(dir / "nope.npz"), (dir / "nope.npz").string() + ": ");
  EXPECT_SH_ERROR(read_npz(dir), dir.string() + ": ");  // a folder
}

TEST(IoNpz, EmptyFileIsAnError) {
  const auto dir = sh::testing::temp_dir("npz_empty_file");
  test::write_bytes(dir / "e.npz", "");
  EXPECT_SH_ERROR(read_npz(dir / "e.npz"), (dir / "e.npz").string() + ": ", "empty");
}

TEST(IoNpz, NotAZipIsAnError) {
  const auto dir = sh::testing::temp_dir("npz_not_zip");
  test::write_bytes(dir / "text.npz", "this is a text file, not a zip archive\n");
  EXPECT_SH_ERROR(read_npz(dir / "text.npz"), (dir / "text.npz").string() + ": not an npz (zip) archive");
  write_npy(dir / "single.npz", make_vector({1, 2}));  // a .npy under the wrong name
  EXPECT_SH_ERROR(read_npz(dir / "single.npz"), "not an npz (zip) archive", "read_npy");
}

TEST(IoNpz, TruncatedArchiveIsAnError) {
  const auto dir = sh::testing::temp_dir("npz_truncated");
  write_npz(dir / "full.npz", sample_members(), false);
  const std::string full = test::read_bytes(dir / "full.npz");
  test::write_bytes(dir / "half.npz", full.substr(0, full.size() / 2));
  EXPECT_SH_ERROR(read_npz(dir / "half.npz"), (dir / "half.npz").string() + ": ", "truncated");
}

TEST(IoNpz, TruncatedRealBeat2IsAnError) {
  SH_REQUIRE_SHARED(real, "beat2-sample/2_scott_0_1_1.npz");
  const auto dir = sh::testing::temp_dir("npz_truncated_real");
  const std::string full = test::read_bytes(real);
  test::write_bytes(dir / "half.npz", full.substr(0, full.size() / 2));
  EXPECT_SH_ERROR(read_npz(dir / "half.npz"), (dir / "half.npz").string() + ": ", "truncated");
}

TEST(IoNpz, CorruptStoredMemberIsACrcError) {
  const auto dir = sh::testing::temp_dir("npz_crc");
  NpzMembers m;
  m["a"] = make_array(std::vector<double>(50, 2.0), {50}, DType::kF8);
  write_npz(dir / "ok.npz", m, false);
  std::string bytes = test::read_bytes(dir / "ok.npz");
  const std::size_t at = bytes.find(serialize_npy(m["a"])) + 200;  // inside the array data
  bytes[at] ^= 0x55;
  test::write_bytes(dir / "bad.npz", bytes);
  EXPECT_SH_ERROR(read_npz(dir / "bad.npz"), (dir / "bad.npz").string() + "[a]: ", "CRC");
}

TEST(IoNpz, CorruptDeflatedMemberIsAnError) {
  const auto dir = sh::testing::temp_dir("npz_corrupt_deflate");
  write_npz(dir / "ok.npz", sample_members(), true);
  const std::string ok = test::read_bytes(dir / "ok.npz");
  // Damage the middle of the compressed stream of "poses" (its local header comes first).
  const std::size_t name_at = ok.find("poses.npy");
  ASSERT_NE(name_at, std::string::npos);
  const std::size_t header = name_at - 30;
  ASSERT_EQ(ok.substr(header, 4), std::string("PK\x03\x04", 4));
  const auto u16 = [&](std::size_t at) { return static_cast<unsigned char>(ok[at]) | (static_cast<unsigned char>(ok[at + 1]) << 8); };
  const auto u32 = [&](std::size_t at) { return static_cast<uint32_t>(u16(at)) | (static_cast<uint32_t>(u16(at + 2)) << 16); };
  EXPECT_EQ(u16(header + 8), 8);  // deflate
  const std::size_t data = name_at + 9 + u16(header + 28);
  const std::size_t middle = data + u32(header + 18) / 2;
  std::string bytes = ok;
  for (int i = 0; i < 8; ++i) bytes[middle + i] = static_cast<char>(bytes[middle + i] ^ 0xA5);
  test::write_bytes(dir / "bad.npz", bytes);
  EXPECT_SH_ERROR(read_npz(dir / "bad.npz"), (dir / "bad.npz").string() + "[poses]: ");
}

TEST(IoNpz, CorruptNpyInsideAValidZipNamesTheMember) {
  const auto dir = sh::testing::temp_dir("npz_bad_member");
  std::string npy = serialize_npy(make_vector({1, 2, 3}, DType::kF8));
  test::write_bytes(dir / "magic.npz", test::make_stored_zip({{"x.npy", "NOTNUMPY" + npy.substr(8)}}));
  EXPECT_SH_ERROR(read_npz(dir / "magic.npz"), (dir / "magic.npz").string() + "[x]: ", "magic");
  test::write_bytes(dir / "short.npz", test::make_stored_zip({{"x.npy", npy.substr(0, npy.size() - 3)}}));
  EXPECT_SH_ERROR(read_npz(dir / "short.npz"), (dir / "short.npz").string() + "[x]: ", "data shorter");
  std::string big = npy;
  big.replace(big.find("'<f8'"), 5, "'>f8'");
  test::write_bytes(dir / "big.npz", test::make_stored_zip({{"x.npy", big}}));
  EXPECT_SH_ERROR(read_npz(dir / "big.npz"), "[x]: ", "big-endian");
  test::write_bytes(dir / "empty_member.npz", test::make_stored_zip({{"x.npy", ""}}));
  EXPECT_SH_ERROR(read_npz(dir / "empty_member.npz"), "[x]: ", "empty member");
}

TEST(IoNpz, RealBeat2Clip) {
  SH_REQUIRE_SHARED(path, "beat2-sample/2_scott_0_1_1.npz");
  const NpzFile npz = read_npz(path);
  EXPECT_TRUE(npz.warnings.empty());
  std::vector<std::string> keys;
  for (const auto& [k, v] : npz.members) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"betas", "expressions", "gender", "mocap_frame_rate", "model",
                                            "poses", "trans"}));
  const NpyArray& poses = npz.at("poses");
  EXPECT_EQ(poses.dtype, DType::kF4);
  EXPECT_EQ(poses.shape, (std::vector<int64_t>{1906, 165}));
  const NpyArray& trans = npz.at("trans");
  EXPECT_EQ(trans.dtype, DType::kF8);
  EXPECT_EQ(trans.shape, (std::vector<int64_t>{1906, 3}));
  const NpyArray& betas = npz.at("betas");
  EXPECT_EQ(betas.dtype, DType::kF4);
  EXPECT_EQ(betas.shape, (std::vector<int64_t>{300}));
  const NpyArray& expressions = npz.at("expressions");
  EXPECT_EQ(expressions.dtype, DType::kF8);
  EXPECT_EQ(expressions.shape, (std::vector<int64_t>{1906, 100}));
  EXPECT_EQ(npz.at("model").dtype, DType::kUnicode);
  EXPECT_EQ(npz.at("model").to_string(), "smplx2020");
  EXPECT_EQ(npz.at("gender").to_string(), "neutral");
  EXPECT_EQ(npz.at("mocap_frame_rate").to_scalar(), 30);
  require_shape(poses, {-1, 165}, npz.path, "poses");

  // Plausible motion: finite axis-angles (|angle| < 2 pi) and a root a person's height up.
  double largest = 0.0;
  for (double v : poses.to_doubles()) {
    ASSERT_TRUE(std::isfinite(v));
    largest = std::max(largest, std::abs(v));
  }
  EXPECT_LT(largest, 2 * M_PI);
  EXPECT_GT(largest, 0.1);
  const motion::RowMatrixXd t = trans.to_matrix();
  EXPECT_TRUE(t.allFinite());
  EXPECT_GT(t.col(1).mean(), 0.5);
  EXPECT_LT(t.col(1).mean(), 2.0);
}

// Truncations at many offsets and random damage: always sh::Error or a correct read.
TEST(IoNpz, GarbageNeverCrashes) {
  const auto dir = sh::testing::temp_dir("npz_garbage");
  std::mt19937 rng(99);
  const auto path = dir / "g.npz";
  for (bool compressed : {false, true}) {
    write_npz(dir / "src.npz", sample_members(), compressed);
    const std::string valid = test::read_bytes(dir / "src.npz");
    int truncations = 0;
    for (std::size_t n = 1; n < valid.size(); n += 1 + n / 64) {
      test::write_bytes(path, valid.substr(0, n));
      EXPECT_THROW(read_npz(path), sh::Error) << "truncated to " << n << " of " << valid.size();
      ++truncations;
    }
    EXPECT_GT(truncations, 100);
    int errors = 0, reads = 0;
    for (int iter = 0; iter < 400; ++iter) {
      std::string bytes = valid;
      const int edits = 1 + static_cast<int>(rng() % 6);
      for (int e = 0; e < edits; ++e) bytes[rng() % bytes.size()] = static_cast<char>(rng() % 256);
      test::write_bytes(path, bytes);
      try {
        const NpzFile npz = read_npz(path);
        ++reads;
        for (const auto& [k, a] : npz.members) EXPECT_EQ(static_cast<int64_t>(a.data.size()), a.size() * a.item_size);
      } catch (const sh::Error&) {
        ++errors;
      }
    }
    EXPECT_GT(errors, 200);
    EXPECT_EQ(errors + reads, 400);
  }
  for (int iter = 0; iter < 200; ++iter) {
    std::string bytes = iter % 2 ? std::string("PK\x03\x04", 4) : std::string();
    const std::size_t n = 1 + rng() % 3000;
    for (std::size_t i = 0; i < n; ++i) bytes.push_back(static_cast<char>(rng() % 256));
    test::write_bytes(path, bytes);
    EXPECT_THROW(read_npz(path), sh::Error);
  }
}

}  // namespace
}  // namespace sh::io
