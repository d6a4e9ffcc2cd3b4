// Plots through gnuplot: training curves from train-rvq's scalars.csv and x/y sweeps.
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "sh/core/files.h"
#include "sh/render/plot.h"
#include "sh/testing/testing.h"

namespace {
namespace fs = std::filesystem;
using namespace sh::render;

bool have_gnuplot() { return std::system("command -v gnuplot > /dev/null 2>&1") == 0; }

// The columns train-rvq writes (lib/nn/src/train.cpp scalar_columns) for parts upper, hands.
fs::path scalars_csv(const fs::path& dir, int steps) {
  std::string text = "step,lr,loss";
  for (const char* p : {"upper", "hands"}) {
    for (const char* k : {"_loss", "_recon", "_commit", "_perplexity", "_resets", "_active"}) text += std::string(",") + p + k;
  }
  text += ",windows_per_s,elapsed_s\n";
  for (int s = 1; s <= steps; ++s) {
    const double l = 2.0 * std::exp(-0.05 * s) + 0.01;
    text += std::to_string(s) + ",0.0002," + std::to_string(2 * l);
    for (int p = 0; p < 2; ++p) {
      text += "," + std::to_string(l) + "," + std::to_string(0.8 * l) + "," + std::to_string(0.2 * l) + "," +
              std::to_string(10 + s) + ",0," + std::to_string(100 + p);
    }
    text += s == 3 ? ",nan,1\n" : ",12.5," + std::to_string(0.1 * s) + "\n";  // a missing value
  }
  const fs::path p = dir / "scalars.csv";
  sh::write_file_atomic(p, text);
  return p;
}

TEST(Plot, TrainingCurvesAsPngAndSvg) {
  if (!have_gnuplot()) GTEST_SKIP() << "needs gnuplot (Debian package gnuplot-nox)";
  const fs::path dir = sh::testing::temp_dir("plot_training");
  const fs::path csv = scalars_csv(dir, 60);
  plot_training_curves(csv, dir / "curves.png");
  const std::string png = sh::read_file(dir / "curves.png");
  ASSERT_GT(png.size(), 5000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  plot_training_curves(csv, dir / "curves.svg");
  const std::string svg = sh::read_file(dir / "curves.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  for (const char* name : {"upper_loss", "hands_recon", "upper_perplexity", "learning rate"}) {
    EXPECT_NE(svg.find(name), std::string::npos) << name;
  }
  // Only the inputs and the two plots: no temporaries.
  EXPECT_EQ(sh::testing::list_files(dir).size(), 3u);
}

TEST(Plot, SweepFromCsvColumns) {
  if (!have_gnuplot()) GTEST_SKIP() << "needs gnuplot (Debian package gnuplot-nox)";
  const fs::path dir = sh::testing::temp_dir("plot_sweep");
  sh::write_file_atomic(dir / "sweep.csv", "cfg_scale,fgd,bc\n1,0.9,0.40\n1.5,0.7,0.42\n2,0.62,0.45\n3,0.8,0.47\n");
  PlotOptions o;
  o.title = "FGD against the CFG scale";
  plot_csv(dir / "sweep.csv", "cfg_scale", {"fgd", "bc"}, o, dir / "sweep.svg");
  const std::string svg = sh::read_file(dir / "sweep.svg");
  EXPECT_NE(svg.find("FGD against the CFG scale"), std::string::npos);
  EXPECT_NE(svg.find("cfg_scale"), std::string::npos);
  plot_series({Series{"a", {1, 2, 3}, {3, 1, 2}}}, PlotOptions{}, dir / "series.png");
  EXPECT_EQ(sh::read_file(dir / "series.png").substr(1, 3), "PNG");
}

TEST(Plot, BadInputIsAnErrorNamingTheFile) {
  const fs::path dir = sh::testing::temp_dir("plot_bad");
  sh::write_file_atomic(dir / "ragged.csv", "a,b\n1,2\n3\n");
  EXPECT_SH_ERROR(read_csv_table(dir / "ragged.csv"), "ragged.csv", "line 3");
  sh::write_file_atomic(dir / "word.csv", "a,b\n1,x\n");
  EXPECT_SH_ERROR(read_csv_table(dir / "word.csv"), "word.csv", "'x' is not a number");
  sh::write_file_atomic(dir / "ok.csv", "a,b\n1,2\n");
  EXPECT_SH_ERROR(plot_csv(dir / "ok.csv", "a", {"c"}, {}, dir / "p.png"), "ok.csv", "no column 'c'", "a, b");
  EXPECT_SH_ERROR(plot_csv(dir / "ok.csv", "a", {"b"}, {}, dir / "p.jpg"), "p.jpg", ".png or .svg");
  EXPECT_SH_ERROR(plot_training_curves(dir / "ok.csv", dir / "p.png"), "ok.csv", "step");
  EXPECT_SH_ERROR(read_csv_table(dir / "missing.csv"), "missing.csv");
  EXPECT_FALSE(fs::exists(dir / "p.png"));
}

}  // namespace
