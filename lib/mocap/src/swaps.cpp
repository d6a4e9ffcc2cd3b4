#include "sh/mocap/swaps.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace sh::mocap {
namespace {

void check_inputs(const io::MarkerTrajectories& trajectories, const std::vector<int>& segment,
                  const char* what) {
  const int markers = trajectories.num_markers();
  if (trajectories.positions.cols() != 3 * static_cast<Eigen::Index>(markers)) {
    throw std::invalid_argument(std::string(what) + ": positions has " +
                                std::to_string(trajectories.positions.cols()) + " columns for " +
                                std::to_string(markers) + " markers (needs 3 per marker)");
  }
  if (segment.size() != static_cast<size_t>(markers)) {
    throw std::invalid_argument(std::string(what) + ": segment has " +
                                std::to_string(segment.size()) + " entries for " +
                                std::to_string(markers) + " markers");
  }
}

double distance(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

struct Neighbour {
  int marker;
  double reference;  // metres
};

struct Check {
  int bad = 0;
  int seen = 0;
  double deviation = 0.0;  // sum of |distance - reference| over seen neighbours
};

// Distance checks of one frame against the reference distances, optionally with two markers'
// positions exchanged.
class Checker {
 public:
  Checker(const motion::RowMatrixXd& positions,
          const std::vector<std::vector<Neighbour>>& neighbours, double tolerance)
      : p_(positions), neighbours_(neighbours), tolerance_(tolerance) {}

  // Raw sample of marker k at frame t, nullptr in a gap.
  const double* at(int t, int k) const {
    const double* x = p_.data() + static_cast<Eigen::Index>(t) * p_.cols() + 3 * k;
    return std::isnan(x[0]) ? nullptr : x;
  }

  // Marker k placed at xk, its neighbours where they are except i and j exchanged (-1: none)
  // and those flagged in `hidden` (may be null).
  Check check(int t, int k, const double* xk, int i = -1, int j = -1,
              const std::vector<uint8_t>* hidden = nullptr) const {
    Check c;
    const double* xi = i >= 0 ? at(t, i) : nullptr;
    const double* xj = j >= 0 ? at(t, j) : nullptr;
    for (const Neighbour& n : neighbours_[static_cast<size_t>(k)]) {
      if (hidden != nullptr && (*hidden)[static_cast<size_t>(n.marker)]) continue;
      const double* xn = n.marker == i ? xj : n.marker == j ? xi : at(t, n.marker);
      if (xn == nullptr) continue;
      const double dev = std::abs(distance(xk, xn) - n.reference);
      ++c.seen;
      c.deviation += dev;
      if (dev > tolerance_) ++c.bad;
    }
    return c;
  }

  // Both seen, and exchanging them is not worse than leaving them.
  bool exchange_not_worse(int t, int i, int j) const {
    const double* xi = at(t, i);
    const double* xj = at(t, j);
    if (xi == nullptr || xj == nullptr) return false;
    const int raw = check(t, i, xi).bad + check(t, j, xj).bad;
    const int exchanged = check(t, i, xj, i, j).bad + check(t, j, xi, i, j).bad;
    return exchanged <= raw;
  }

  // How much more the raw tracks step between frames b-1 and b than the crossed ones do (large
  // where the two labels switched markers); -inf when a sample is missing.
  double jump(int b, int i, int j) const {
    if (b <= 0 || b >= p_.rows()) return -std::numeric_limits<double>::infinity();
    const double *i0 = at(b - 1, i), *i1 = at(b, i), *j0 = at(b - 1, j), *j1 = at(b, j);
    if (!i0 || !i1 || !j0 || !j1) return -std::numeric_limits<double>::infinity();
    return distance(i1, i0) + distance(j1, j0) - distance(i1, j0) - distance(j1, i0);
  }

 private:
  const motion::RowMatrixXd& p_;
  const std::vector<std::vector<Neighbour>>& neighbours_;
  double tolerance_;
};

struct Run {
  int a, b, first, last;
};

// Grows a run over the ambiguous frames next to it and puts each end at the strongest jump.
void place_ends(const Checker& checker, int frames, int reach, Run* run) {
  int last = run->last;
  while (last + 1 < frames && last + 1 - run->last <= reach &&
         checker.exchange_not_worse(last + 1, run->a, run->b)) {
    ++last;
  }
  int best_boundary = run->last + 1;  // first frame no longer swapped
  double best = checker.jump(best_boundary, run->a, run->b);
  for (int boundary = run->last + 2; boundary <= last + 1; ++boundary) {
    const double j = checker.jump(boundary, run->a, run->b);
    if (j > best) {
      best = j;
      best_boundary = boundary;
    }
  }
  run->last = best_boundary - 1;

  int first = run->first;
  while (first - 1 >= 0 && run->first - (first - 1) <= reach &&
         checker.exchange_not_worse(first - 1, run->a, run->b)) {
    --first;
  }
  best_boundary = run->first;  // first swapped frame
  best = checker.jump(best_boundary, run->a, run->b);
  for (int boundary = run->first - 1; boundary >= first; --boundary) {
    const double j = checker.jump(boundary, run->a, run->b);
    if (j > best) {
      best = j;
      best_boundary = boundary;
    }
  }
  run->first = best_boundary;
}

}  // namespace

void validate(const SwapOptions& options) {
  if (!(options.tolerance_m > 0.0) || !std::isfinite(options.tolerance_m)) {
    throw std::invalid_argument("swap repair: tolerance_m must be a positive number, got " +
                                std::to_string(options.tolerance_m));
  }
  if (!(options.end_search_s >= 0.0) || !std::isfinite(options.end_search_s)) {
    throw std::invalid_argument("swap repair: end_search_s must be >= 0, got " +
                                std::to_string(options.end_search_s));
  }
}

Eigen::MatrixXd reference_distances(const io::MarkerTrajectories& trajectories,
                                    const std::vector<int>& segment, int min_covisible_frames) {
  check_inputs(trajectories, segment, "reference_distances");
  const int markers = trajectories.num_markers();
  const int frames = trajectories.num_frames();
  Eigen::MatrixXd ref =
      Eigen::MatrixXd::Constant(markers, markers, std::numeric_limits<double>::quiet_NaN());
  const motion::RowMatrixXd& p = trajectories.positions;
  std::vector<double> d;
  for (int i = 0; i < markers; ++i) {
    if (segment[static_cast<size_t>(i)] < 0) continue;
    for (int j = i + 1; j < markers; ++j) {
      if (segment[static_cast<size_t>(j)] != segment[static_cast<size_t>(i)]) continue;
      d.clear();
      for (int t = 0; t < frames; ++t) {
        const double* xi = p.data() + static_cast<Eigen::Index>(t) * p.cols() + 3 * i;
        const double* xj = p.data() + static_cast<Eigen::Index>(t) * p.cols() + 3 * j;
        if (!std::isnan(xi[0]) && !std::isnan(xj[0])) d.push_back(distance(xi, xj));
      }
      if (static_cast<int>(d.size()) < std::max(1, min_covisible_frames)) continue;
      const size_t half = d.size() / 2;
      std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(half), d.end());
      double median = d[half];
      if (d.size() % 2 == 0) {
        median = 0.5 * (median + *std::max_element(d.begin(),
                                                   d.begin() + static_cast<std::ptrdiff_t>(half)));
      }
      ref(i, j) = ref(j, i) = median;
    }
  }
  return ref;
}

SwapReport repair_swaps(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                        const SwapOptions& options) {
  if (trajectories == nullptr) throw std::invalid_argument("repair_swaps: no trajectories");
  check_inputs(*trajectories, segment, "repair_swaps");
  if (!(trajectories->rate_hz > 0.0) || !std::isfinite(trajectories->rate_hz)) {
    throw std::invalid_argument("repair_swaps: rate_hz must be a positive number, got " +
                                std::to_string(trajectories->rate_hz));
  }
  validate(options);
  const int markers = trajectories->num_markers();
  const int frames = trajectories->num_frames();
  motion::RowMatrixXd& p = trajectories->positions;

  SwapReport report;
  report.ghosts_cleared = options.clear_unresolved;
  for (auto* v :
       {&report.swap_events, &report.frames_swapped, &report.ghost_runs, &report.ghost_frames}) {
    v->assign(static_cast<size_t>(markers), 0);
  }

  const Eigen::MatrixXd ref =
      reference_distances(*trajectories, segment, options.min_covisible_frames);
  std::vector<std::vector<Neighbour>> neighbours(static_cast<size_t>(markers));
  for (int i = 0; i < markers; ++i) {
    for (int j = 0; j < markers; ++j) {
      if (j != i && !std::isnan(ref(i, j)))
        neighbours[static_cast<size_t>(i)].push_back({j, ref(i, j)});
    }
  }
  const Checker checker(p, neighbours, options.tolerance_m);

  // Step 2: per-frame swap decisions, as frame lists per pair. The exchange that mends the most
  // bad distances goes first and is made before the next is sought (undone at the end of the
  // frame): a wrong marker also makes its neighbours' distances bad, and two of those may look
  // exchangeable until the wrong marker is put right.
  std::map<std::pair<int, int>, std::vector<int>> pair_frames;
  std::vector<uint8_t> taken(static_cast<size_t>(markers));
  std::vector<int> raw_bad(static_cast<size_t>(markers));
  std::vector<std::pair<int, int>> applied;
  auto exchange_rows = [&](int t, int a, int b) {
    for (int c = 0; c < 3; ++c) std::swap(p(t, 3 * a + c), p(t, 3 * b + c));
  };
  for (int t = 0; t < frames; ++t) {
    applied.clear();
    std::fill(taken.begin(), taken.end(), 0);
    for (;;) {
      bool any_bad = false;
      for (int m = 0; m < markers; ++m) {
        const double* xm = checker.at(t, m);
        raw_bad[static_cast<size_t>(m)] = xm != nullptr ? checker.check(t, m, xm).bad : 0;
        any_bad = any_bad || raw_bad[static_cast<size_t>(m)] > 0;
      }
      if (!any_bad) break;
      int best_a = -1, best_b = -1, best_gain = 0;
      double best_deviation = std::numeric_limits<double>::infinity();
      for (int i = 0; i < markers; ++i) {
        if (raw_bad[static_cast<size_t>(i)] == 0 || taken[static_cast<size_t>(i)]) continue;
        const double* xi = checker.at(t, i);
        for (int j = 0; j < markers; ++j) {
          const double* xj = checker.at(t, j);
          if (j == i || xj == nullptr || taken[static_cast<size_t>(j)] ||
              neighbours[static_cast<size_t>(j)].empty()) {
            continue;
          }
          if (distance(xi, xj) <= options.tolerance_m) continue;
          const Check ci = checker.check(t, i, xj, i, j);
          if (ci.bad > 0 || ci.seen == 0) continue;
          const Check cj = checker.check(t, j, xi, i, j);
          if (cj.bad > 0 || cj.seen == 0) continue;
          // All bad distances at i and j are mended (the i-j distance itself never changes).
          const int gain = raw_bad[static_cast<size_t>(i)] + raw_bad[static_cast<size_t>(j)];
          const double deviation = ci.deviation + cj.deviation;
          if (gain > best_gain || (gain == best_gain && deviation < best_deviation)) {
            best_gain = gain;
            best_deviation = deviation;
            best_a = std::min(i, j);
            best_b = std::max(i, j);
          }
        }
      }
      if (best_a < 0) break;
      exchange_rows(t, best_a, best_b);
      taken[static_cast<size_t>(best_a)] = taken[static_cast<size_t>(best_b)] = 1;
      applied.emplace_back(best_a, best_b);
    }
    for (auto it = applied.rbegin(); it != applied.rend(); ++it) {
      exchange_rows(t, it->first, it->second);
      pair_frames[*it].push_back(t);
    }
  }

  // Step 3: runs, merged across ambiguous holes, ends placed at the jumps.
  const int reach =
      static_cast<int>(std::floor(options.end_search_s * trajectories->rate_hz + 1e-6));
  std::vector<Run> runs;
  for (const auto& [pair, list] : pair_frames) {
    std::vector<Run> pair_runs;
    for (int t : list) {
      if (!pair_runs.empty() && pair_runs.back().last + 1 == t) {
        pair_runs.back().last = t;
      } else if (!pair_runs.empty()) {
        // The hole is bridged when nothing in it speaks against the swap going on: every frame
        // either ambiguous or missing one of the two, and no jump where the labels switch back.
        Run& prev = pair_runs.back();
        bool bridge = true;
        for (int h = prev.last + 1; h < t && bridge; ++h) {
          const bool both_seen = checker.at(h, pair.first) && checker.at(h, pair.second);
          bridge = !both_seen || checker.exchange_not_worse(h, pair.first, pair.second);
        }
        for (int b = prev.last + 1; b <= t && bridge; ++b) {
          bridge = !(checker.jump(b, pair.first, pair.second) > options.tolerance_m);
        }
        if (bridge) {
          prev.last = t;
        } else {
          pair_runs.push_back({pair.first, pair.second, t, t});
        }
      } else {
        pair_runs.push_back({pair.first, pair.second, t, t});
      }
    }
    for (Run& run : pair_runs) {
      place_ends(checker, frames, reach, &run);
      runs.push_back(run);
    }
  }
  // Runs that explain the same bad distances compete: with two markers on each of two
  // segments, exchanging either pair mends the same distances (the thigh markers or their
  // knee mates), and the frames alone cannot tell which. The labels that truly switched jump
  // where the run starts and ends; the others move as the body does. So the run with the larger
  // jumps at its ends goes first, and a run is dropped where it overlaps one already taken that
  // involves the same segments (or the same markers, for markers of no known segment).
  auto step = [&](int t, int m) {
    if (t <= 0 || t >= frames) return 0.0;
    const double* x0 = checker.at(t - 1, m);
    const double* x1 = checker.at(t, m);
    return x0 && x1 ? distance(x0, x1) : 0.0;
  };
  std::vector<double> jump_score(runs.size());
  for (size_t r = 0; r < runs.size(); ++r) {
    const Run& run = runs[r];
    jump_score[r] = step(run.first, run.a) + step(run.first, run.b) + step(run.last + 1, run.a) +
                    step(run.last + 1, run.b);
  }
  std::vector<size_t> order(runs.size());
  for (size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::sort(order.begin(), order.end(), [&](size_t x, size_t y) {
    if (jump_score[x] != jump_score[y]) return jump_score[x] > jump_score[y];
    const int lx = runs[x].last - runs[x].first, ly = runs[y].last - runs[y].first;
    return lx != ly ? lx > ly : runs[x].first < runs[y].first;
  });
  // Claims per frame and "owner": a marker's segment, or the marker itself (as -1 - m) when it
  // has none.
  auto owner = [&](int m) { return segment[static_cast<size_t>(m)] >= 0 ? segment[static_cast<size_t>(m)] : -1 - m; };
  std::vector<std::vector<int>> claimed(static_cast<size_t>(frames));
  auto taken_by = [&](int t, int m) {
    const auto& c = claimed[static_cast<size_t>(t)];
    return std::find(c.begin(), c.end(), owner(m)) != c.end();
  };
  for (size_t r : order) {
    const Run& run = runs[r];
    bool free = true;
    for (int t = run.first; t <= run.last && free; ++t) free = !taken_by(t, run.a) && !taken_by(t, run.b);
    if (!free) continue;
    for (int t = run.first; t <= run.last; ++t) {
      claimed[static_cast<size_t>(t)].push_back(owner(run.a));
      claimed[static_cast<size_t>(t)].push_back(owner(run.b));
      for (int c = 0; c < 3; ++c) std::swap(p(t, 3 * run.a + c), p(t, 3 * run.b + c));
    }
    report.swaps.push_back({run.a, run.b, run.first, run.last});
    for (int m : {run.a, run.b}) {
      ++report.swap_events[static_cast<size_t>(m)];
      report.frames_swapped[static_cast<size_t>(m)] += run.last - run.first + 1;
    }
  }
  std::sort(report.swaps.begin(), report.swaps.end(), [](const SwapEvent& x, const SwapEvent& y) {
    return x.first_frame != y.first_frame ? x.first_frame < y.first_frame : x.marker_a < y.marker_a;
  });

  // Step 4: ghosts, worst first per frame.
  std::vector<uint8_t> ghost(static_cast<size_t>(frames) * markers);
  std::vector<uint8_t> hidden(static_cast<size_t>(markers));
  for (int t = 0; t < frames; ++t) {
    std::fill(hidden.begin(), hidden.end(), 0);
    for (;;) {
      int worst = -1;
      double worst_fraction = 0.0;
      for (int m = 0; m < markers; ++m) {
        const double* xm = checker.at(t, m);
        if (xm == nullptr || hidden[static_cast<size_t>(m)] ||
            neighbours[static_cast<size_t>(m)].empty()) {
          continue;
        }
        const Check c = checker.check(t, m, xm, -1, -1, &hidden);
        if (c.seen < 2 || 2 * c.bad <= c.seen) continue;
        const double fraction = static_cast<double>(c.bad) / c.seen;
        if (fraction > worst_fraction) {
          worst_fraction = fraction;
          worst = m;
        }
      }
      if (worst < 0) break;
      hidden[static_cast<size_t>(worst)] = 1;
      ghost[static_cast<size_t>(t) * markers + worst] = 1;
    }
  }
  for (int m = 0; m < markers; ++m) {
    int t = 0;
    while (t < frames) {
      if (!ghost[static_cast<size_t>(t) * markers + m]) {
        ++t;
        continue;
      }
      GhostRun run;
      run.marker = m;
      run.first_frame = t;
      while (t < frames && ghost[static_cast<size_t>(t) * markers + m]) ++t;
      run.last_frame = t - 1;
      report.ghosts.push_back(run);
      ++report.ghost_runs[static_cast<size_t>(m)];
      report.ghost_frames[static_cast<size_t>(m)] += run.frames();
    }
  }
  if (options.clear_unresolved) {
    for (const GhostRun& run : report.ghosts) {
      for (int t = run.first_frame; t <= run.last_frame; ++t) trajectories->clear(t, run.marker);
    }
  }
  return report;
}

}  // namespace sh::mocap
