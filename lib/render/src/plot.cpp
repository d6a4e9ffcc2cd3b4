// Plots through a gnuplot subprocess (plot.h).
#include "sh/render/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sh/core/error.h"
#include "sh/core/files.h"

extern char** environ;

namespace sh::render {
namespace fs = std::filesystem;
namespace {

std::atomic<int> g_counter{0};

// A gnuplot single-quoted string: ' is written twice.
std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out + "'";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A scratch folder removed on scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("sh-plot-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string terminal_for(const fs::path& out, const PlotOptions& o) {
  const std::string ext = out.extension().string();
  char buf[160];
  if (ext == ".png") {
    std::snprintf(buf, sizeof buf, "set terminal pngcairo size %d,%d enhanced font 'DejaVu Sans,11' linewidth 1.5\n",
                  o.width, o.height);
  } else if (ext == ".svg") {
    std::snprintf(buf, sizeof buf, "set terminal svg size %d,%d dynamic enhanced font 'DejaVu Sans,11' linewidth 1.5\n",
                  o.width, o.height);
  } else {
    throw Error(out.string(), "the plot must be a .png or .svg file");
  }
  return buf;
}

// Runs gnuplot on the script; the plot goes to file.temp_path() and is committed on success.
void run_gnuplot(const std::string& script, const fs::path& out, const PlotOptions& o, AtomicFile* file,
                 const TempDir& dir) {
  const fs::path script_path = dir.path / "plot.gp", log = dir.path / "gnuplot.log";
  write_file_atomic(script_path, script);
  std::vector<std::string> args = {o.gnuplot, script_path.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, o.gnuplot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Error(out.string(), "cannot start " + o.gnuplot + " (Debian package gnuplot-nox): " + std::strerror(rc));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::string msg;
  try {
    msg = read_file(log);
  } catch (const std::exception&) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw Error(out.string(), "gnuplot failed: " + msg);
  std::error_code ec;
  if (!fs::exists(file->temp_path()) || fs::file_size(file->temp_path(), ec) == 0)
    throw Error(out.string(), "gnuplot wrote nothing: " + msg);
  file->commit();
}

// `out` picks the terminal by its extension; gnuplot writes to `temp`.
std::string header(const PlotOptions& o, const fs::path& out, const fs::path& temp) {
  std::string s = terminal_for(out, o);
  s += "set output " + quote(temp.string()) + "\n";
  s += "set datafile separator ','\nset datafile missing 'NaN'\n";
  s += "set grid lc rgb '#d0d0d0'\nset key top right noenhanced opaque box lc rgb '#c0c0c0'\n";
  s += "set border lc rgb '#404040'\n";
  return s;
}

std::string labels(const PlotOptions& o) {
  std::string s;
  if (!o.title.empty()) s += "set title " + quote(o.title) + " noenhanced\n";
  s += "set xlabel " + quote(o.xlabel) + " noenhanced\n";
  s += "set ylabel " + quote(o.ylabel) + " noenhanced\n";
  s += o.log_y ? "set logscale y\n" : "unset logscale y\n";
  return s;
}

}  // namespace

const std::vector<double>& CsvTable::at(const fs::path& where, const std::string& column) const {
  const auto it = values.find(column);
  if (it == values.end()) {
    std::string known;
    for (const auto& c : columns) known += (known.empty() ? "" : ", ") + c;
    throw Error(where.string(), "no column '" + column + "' (columns: " + known + ")");
  }
  return it->second;
}

CsvTable read_csv_table(const fs::path& path) {
  std::istringstream in(read_file(path));
  std::string line;
  CsvTable t;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::string cur;
    for (char c : l) {
      if (c == ',') {
        f.push_back(cur);
        cur.clear();
      } else if (c != '\r') {
        cur += c;
      }
    }
    f.push_back(cur);
    for (auto& s : f) {
      while (!s.empty() && (s.front() == ' ' || s.front() == '"')) s.erase(s.begin());
      while (!s.empty() && (s.back() == ' ' || s.back() == '"')) s.pop_back();
    }
    return f;
  };
  if (!std::getline(in, line) || line.find_first_not_of(" \r") == std::string::npos)
    throw Error(path.string(), "empty file (expected a header row)");
  t.columns = split(line);
  for (const auto& c : t.columns) {
    if (c.empty()) throw Error(path.string(), "empty column name in the header");
    if (t.values.count(c)) throw Error(path.string(), "column '" + c + "' appears twice in the header");
    t.values[c];
  }
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.find_first_not_of(" \r") == std::string::npos) continue;
    const auto f = split(line);
    if (f.size() != t.columns.size())
      throw Error(path.string(), "line " + std::to_string(row) + " has " + std::to_string(f.size()) + " fields, the header " +
                                     std::to_string(t.columns.size()));
    for (size_t i = 0; i < f.size(); ++i) {
      double v = std::nan("");
      if (!f[i].empty() && f[i] != "nan" && f[i] != "NaN" && f[i] != "-nan") {
        char* end = nullptr;
        v = std::strtod(f[i].c_str(), &end);
        if (end == f[i].c_str() || *end != '\0')
          throw Error(path.string(), "line " + std::to_string(row) + ", column '" + t.columns[i] + "': '" + f[i] +
                                         "' is not a number");
      }
      t.values[t.columns[i]].push_back(v);
    }
  }
  return t;
}

void plot_series(const std::vector<Series>& series, const PlotOptions& o, const fs::path& out) {
  if (series.empty()) throw Error(out.string(), "nothing to plot (no series)");
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) throw Error(out.string(), "series '" + s.name + "' has x and y of different lengths");
    if (s.x.empty()) throw Error(out.string(), "series '" + s.name + "' is empty");
  }
  terminal_for(out, o);  // the extension check before anything runs
  TempDir dir;
  AtomicFile file(out);
  std::string script = header(o, out, file.temp_path()) + labels(o) + "plot ";
  for (size_t i = 0; i < series.size(); ++i) {
    const fs::path data = dir.path / ("series" + std::to_string(i) + ".csv");
    std::string text;
    for (size_t k = 0; k < series[i].x.size(); ++k) text += number(series[i].x[k]) + "," + number(series[i].y[k]) + "\n";
    write_file_atomic(data, text);
    script += (i ? ", " : "") + quote(data.string()) + " using 1:2 with " +
              (o.points ? "linespoints pt 7 ps 0.9" : "lines") + " lw 2 title " + quote(series[i].name) + " noenhanced";
  }
  script += "\n";
  run_gnuplot(script, out, o, &file, dir);
}

void plot_csv(const fs::path& csv, const std::string& x, const std::vector<std::string>& y, const PlotOptions& options,
              const fs::path& out) {
  const CsvTable t = read_csv_table(csv);
  if (y.empty()) throw Error(csv.string(), "no y columns given");
  std::vector<Series> series;
  for (const auto& c : y) series.push_back({c, t.at(csv, x), t.at(csv, c)});
  PlotOptions o = options;
  if (o.xlabel.empty()) o.xlabel = x;
  if (o.ylabel.empty() && y.size() == 1) o.ylabel = y[0];
  plot_series(series, o, out);
}

void plot_training_curves(const fs::path& scalars_csv, const fs::path& out, const PlotOptions& options) {
  const CsvTable t = read_csv_table(scalars_csv);
  const std::vector<double>& step = t.at(scalars_csv, "step");
  auto ends_with = [](const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  struct Panel {
    std::string title;
    bool log_y;
    std::vector<std::string> columns;
  };
  std::vector<Panel> panels = {{"loss", true, {}}, {"reconstruction", true, {}}, {"codebook perplexity", false, {}},
                               {"learning rate", false, {}}, {"gradient norm", true, {}}};
  for (const auto& c : t.columns) {
    if (c == "loss" || ends_with(c, "_loss") || c.rfind("mse_", 0) == 0) panels[0].columns.push_back(c);
    else if (ends_with(c, "_recon")) panels[1].columns.push_back(c);
    else if (ends_with(c, "_perplexity")) panels[2].columns.push_back(c);
    else if (c == "lr") panels[3].columns.push_back(c);
    else if (c == "grad_norm") panels[4].columns.push_back(c);
  }
  std::vector<Panel> used;
  for (auto& p : panels) {
    if (!p.columns.empty()) used.push_back(p);
  }
  if (used.empty())
    throw Error(scalars_csv.string(),
                "none of the training columns (loss, *_loss, mse_*, *_recon, *_perplexity, lr, grad_norm) is present");
  terminal_for(out, options);
  TempDir dir;
  AtomicFile file(out);
  const fs::path data = dir.path / "scalars.csv";
  {
    std::string text;
    for (size_t k = 0; k < step.size(); ++k) {
      text += number(step[k]);
      for (const auto& p : used) {
        for (const auto& c : p.columns) text += "," + number(t.values.at(c)[k]);
      }
      text += "\n";
    }
    write_file_atomic(data, text);
  }
  PlotOptions o = options;
  const int cols = used.size() > 1 ? 2 : 1, rows = static_cast<int>((used.size() + 1) / 2);
  std::string script = header(o, out, file.temp_path());
  script += "set multiplot layout " + std::to_string(rows) + "," + std::to_string(cols) +
            (o.title.empty() ? std::string() : " title " + quote(o.title) + " noenhanced") + "\n";
  int column = 2;
  for (const auto& p : used) {
    PlotOptions po;
    po.title = p.title;
    po.xlabel = "step";
    po.ylabel = p.title;
    // A log axis needs positive values: lr and perplexity are linear, losses logarithmic.
    po.log_y = p.log_y;
    script += labels(po) + "plot ";
    for (size_t i = 0; i < p.columns.size(); ++i) {
      script += (i ? ", " : "") + quote(data.string()) + " using 1:" + std::to_string(column++) +
                " with lines lw 2 title " + quote(p.columns[i]) + " noenhanced";
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  run_gnuplot(script, out, o, &file, dir);
}

}  // namespace sh::render
