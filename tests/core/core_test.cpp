#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "sh/core/cpu.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/core/report.h"
#include "sh/core/runtime.h"
#include "sh/testing/testing.h"

namespace fs = std::filesystem;

TEST(CoreError, MessageNamesPathAndProblem) {
  const sh::Error e("/data/clip.npz", "array 'poses' has shape (3, 2), expected (T, 165)");
  EXPECT_STREQ(e.what(), "/data/clip.npz: array 'poses' has shape (3, 2), expected (T, 165)");
  EXPECT_EQ(e.path(), "/data/clip.npz");
  EXPECT_EQ(e.problem(), "array 'poses' has shape (3, 2), expected (T, 165)");
}

TEST(CoreFiles, AtomicWriteCreatesFolderAndFile) {
  const fs::path dir = sh::testing::temp_dir("atomic_write");
  const fs::path target = dir / "sub" / "out.txt";
  sh::write_file_atomic(target, "hello");
  EXPECT_EQ(sh::read_file(target), "hello");
  // Only the target is left: no temporary files beside it.
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);
}

TEST(CoreFiles, UncommittedAtomicFileLeavesNothing) {
  const fs::path dir = sh::testing::temp_dir("atomic_abort");
  const fs::path target = dir / "out.bin";
  {
    sh::AtomicFile file(target);
    std::ofstream(file.temp_path()) << "half-written";
    ASSERT_TRUE(fs::exists(file.temp_path()));
    // No commit: as if the job threw half-way.
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(sh::testing::list_files(dir).empty());
}

TEST(CoreFiles, AtomicOverwriteReplacesWholeFile) {
  const fs::path dir = sh::testing::temp_dir("atomic_overwrite");
  const fs::path target = dir / "out.txt";
  sh::write_file_atomic(target, "a much longer first version");
  sh::write_file_atomic(target, "short");
  EXPECT_EQ(sh::read_file(target), "short");
}

TEST(CoreFiles, RequireFileErrors) {
  const fs::path dir = sh::testing::temp_dir("require_file");
  const fs::path empty = dir / "empty.npz";
  std::ofstream(empty).close();
  try {
    sh::require_file(dir / "missing.npz");
    FAIL() << "no error for a missing file";
  } catch (const sh::Error& e) {
    EXPECT_EQ(e.path(), (dir / "missing.npz").string());
    EXPECT_EQ(e.problem(), "no such file");
  }
  try {
    sh::require_file(empty);
    FAIL() << "no error for an empty file";
  } catch (const sh::Error& e) {
    EXPECT_EQ(e.problem(), "file is empty");
  }
  try {
    sh::require_file(dir);
    FAIL() << "no error for a folder";
  } catch (const sh::Error& e) {
    EXPECT_NE(e.problem().find("folder"), std::string::npos);
  }
  EXPECT_NO_THROW(sh::require_file(empty, /*non_empty=*/false));
}

TEST(CoreReport, WritesStandardKeysAndAccumulatesTimings) {
  const fs::path dir = sh::testing::temp_dir("report");
  sh::Report report("unit");
  report.inputs()["motion"] = "a.npz";
  report.metrics()["frames"] = 12;
  report.add_timing("fk", 0.25);
  report.add_timing("fk", 0.5);
  { sh::ScopedTimer t(report, "scoped"); }
  report.add_warning("careful");
  report.write(dir / "r.json");
  const auto doc = nlohmann::json::parse(sh::read_file(dir / "r.json"));
  EXPECT_EQ(doc["job"], "unit");
  EXPECT_EQ(doc["inputs"]["motion"], "a.npz");
  EXPECT_EQ(doc["metrics"]["frames"], 12);
  EXPECT_DOUBLE_EQ(doc["timings_s"]["fk"].get<double>(), 0.75);
  EXPECT_GE(doc["timings_s"]["scoped"].get<double>(), 0.0);
  EXPECT_EQ(doc["warnings"][0], "careful");
  EXPECT_GE(doc["machine"]["cores"].get<int>(), 1);
  for (const char* key : {"outputs", "config"}) EXPECT_TRUE(doc.contains(key)) << key;
}

// ./run.sh setup installs libopenblas0-openmp and points libblas.so.3 at it: libtorch on the
// reference BLAS is ~20x slower, so a machine where this fails is mis-configured.
TEST(CoreRuntime, SystemBlasIsOpenBlas) {
  const sh::BlasInfo blas = sh::loaded_blas();
  EXPECT_EQ(blas.kind, "openblas") << "libblas.so.3 resolves to '" << blas.path
                                   << "'; run ./run.sh setup";
  EXPECT_FALSE(blas.path.empty());
}

TEST(CoreCpu, FlagsAreReadAndCappedAtTheOneDnnLevel) {
  const std::string zen5 =
      "fpu sse4_2 avx avx2 fma avx512f avx512dq avx512cd avx512bw avx512vl avx512_vnni avx512_bf16 avx_vnni";
  const sh::CpuFeatures all = sh::parse_cpu_flags(zen5);
  EXPECT_EQ(sh::feature_names(all), (std::vector<std::string>{"AVX2", "FMA", "AVX512F", "AVX512BW", "AVX512VL",
                                                                "AVX512DQ", "AVX512_VNNI", "AVX512_BF16", "AVX_VNNI"}));
  const sh::CpuFeatures avx2 = sh::parse_cpu_flags(zen5, "avx2");
  EXPECT_EQ(avx2.isa_cap, "AVX2");
  EXPECT_EQ(sh::feature_names(avx2), (std::vector<std::string>{"AVX2", "FMA"}));
  // The levels are not one ladder: AVX2_VNNI is below no AVX-512 level.
  const sh::CpuFeatures core = sh::parse_cpu_flags(zen5, "AVX512_CORE");
  EXPECT_TRUE(core.avx512bw);
  EXPECT_FALSE(core.avx512_vnni || core.avx512_bf16 || core.avx_vnni);
  EXPECT_FALSE(sh::parse_cpu_flags(zen5, "AVX512_CORE_BF16").avx_vnni);
  const sh::CpuFeatures vnni2 = sh::parse_cpu_flags(zen5, "AVX2_VNNI");
  EXPECT_TRUE(vnni2.avx_vnni && vnni2.avx2);
  EXPECT_FALSE(vnni2.avx512f);
  EXPECT_EQ(sh::feature_names(sh::parse_cpu_flags(zen5, "ALL")).size(), 9u);
  EXPECT_TRUE(sh::parse_cpu_flags("fpu sse4_2").isa_cap.empty());
  EXPECT_TRUE(sh::feature_names(sh::parse_cpu_flags("fpu sse4_2")).empty());
  EXPECT_THROW(sh::parse_cpu_flags(zen5, "AVX3"), std::invalid_argument);
  // This machine's block in every report names them.
  const nlohmann::json m = sh::machine_summary();
  ASSERT_TRUE(m.contains("cpu_features"));
  EXPECT_EQ(m["cpu_features"].get<std::vector<std::string>>(), sh::feature_names(sh::cpu_features()));
}
