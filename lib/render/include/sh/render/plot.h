// Plots through gnuplot (a subprocess running a generated script; package gnuplot-nox): PNG
// (pngcairo) or SVG, chosen by the output's extension. Written atomically.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace sh::render {

struct Series {
  std::string name;
  std::vector<double> x, y;  // equal lengths; NaN values are gaps
};

struct PlotOptions {
  std::string title, xlabel, ylabel;
  bool log_y = false;
  bool points = true;  // line with point markers (sweeps); false: lines only (curves)
  int width = 960, height = 600;
  std::string gnuplot = "gnuplot";
};

// One panel of x/y series (an evaluation sweep such as FGD against the CFG scale).
void plot_series(const std::vector<Series>& series, const PlotOptions& options,
                 const std::filesystem::path& out);

// A numeric CSV with a header row: column name -> values (empty cells and "nan" are NaN).
// sh::Error "<file>: <problem>" for a missing file, no header, ragged rows, non-numbers.
struct CsvTable {
  std::vector<std::string> columns;
  std::map<std::string, std::vector<double>> values;
  const std::vector<double>& at(const std::filesystem::path& where, const std::string& column) const;
};
CsvTable read_csv_table(const std::filesystem::path& path);

// The sweep from a CSV: x column against one or more y columns.
void plot_csv(const std::filesystem::path& csv, const std::string& x, const std::vector<std::string>& y,
              const PlotOptions& options, const std::filesystem::path& out);

// Training curves from a scalars.csv: train-rvq's (step, lr, loss, then per part <part>_loss
// _recon _commit _perplexity _resets _active, windows_per_s, elapsed_s) or the generator's
// (step, lr, loss, mse_*, grad_norm, ...). One figure of panels against step: losses (loss,
// *_loss, mse_*; log scale), reconstruction (log), codebook perplexity, learning rate, gradient
// norm (log). Panels without columns are left out; a file with none of them is an error.
void plot_training_curves(const std::filesystem::path& scalars_csv, const std::filesystem::path& out,
                          const PlotOptions& options = {});

}  // namespace sh::render
