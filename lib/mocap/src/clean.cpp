#include "sh/mocap/clean.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sh::mocap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct SquareSum {
  double sum = 0.0;
  long count = 0;
  double rms_mm() const { return count > 0 ? 1000.0 * std::sqrt(sum / count) : kNaN; }
};

double jitter_cutoff(double cutoff_hz, double rate_hz) {
  if (!(cutoff_hz > 0.0) || !std::isfinite(cutoff_hz)) {
    throw std::invalid_argument("residual jitter: cutoff_hz must be positive, got " +
                                std::to_string(cutoff_hz));
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("residual jitter: rate_hz must be a positive number, got " +
                                std::to_string(rate_hz));
  }
  return std::min(cutoff_hz, 0.4 * rate_hz);
}

SquareSum jitter_squares(const io::MarkerTrajectories& trajectories, int marker, double cutoff_hz) {
  SquareSum s;
  const int frames = trajectories.num_frames();
  Eigen::VectorXd run[3];
  int t = 0;
  while (t < frames) {
    if (!trajectories.valid(t, marker)) {
      ++t;
      continue;
    }
    const int start = t;
    while (t < frames && trajectories.valid(t, marker)) ++t;
    const int n = t - start;
    if (n < 3) continue;
    Eigen::VectorXd smooth[3];
    for (int c = 0; c < 3; ++c) {
      run[c] = trajectories.positions.block(start, 3 * marker + c, n, 1);
      smooth[c] = zero_phase_lowpass(run[c], 4, cutoff_hz, trajectories.rate_hz);
    }
    for (int i = 0; i < n; ++i) {
      double d2 = 0.0;
      for (int c = 0; c < 3; ++c) d2 += (run[c](i) - smooth[c](i)) * (run[c](i) - smooth[c](i));
      s.sum += d2;
    }
    s.count += n;
  }
  return s;
}

int missing(const io::MarkerTrajectories& trajectories, int marker) {
  int n = 0;
  for (int t = 0; t < trajectories.num_frames(); ++t) n += trajectories.valid(t, marker) ? 0 : 1;
  return n;
}

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json entry_json(const MarkerCleanEntry& e, bool with_name) {
  nlohmann::json j;
  if (with_name) {
    j["label"] = e.label;
    j["segment"] = e.segment;
  }
  j["samples_missing_before"] = e.samples_missing_before;
  j["samples_missing_after"] = e.samples_missing_after;
  j["gaps_found"] = e.gaps_found;
  j["gaps_spline"] = e.gaps_spline;
  j["frames_spline"] = e.frames_spline;
  j["gaps_rigid"] = e.gaps_rigid;
  j["frames_rigid"] = e.frames_rigid;
  j["gaps_left"] = e.gaps_left;
  j["frames_left"] = e.frames_left;
  j["swap_events"] = e.swap_events;
  j["frames_swapped"] = e.frames_swapped;
  j["ghost_runs"] = e.ghost_runs;
  j["frames_cleared"] = e.frames_cleared;
  j["jitter_before_mm"] = number_or_null(e.jitter_before_mm);
  j["jitter_after_mm"] = number_or_null(e.jitter_after_mm);
  return j;
}

nlohmann::json options_json(const CleanOptions& o) {
  return {{"swaps",
           {{"enabled", o.swaps.enabled},
            {"tolerance_m", o.swaps.tolerance_m},
            {"min_covisible_frames", o.swaps.min_covisible_frames},
            {"end_search_s", o.swaps.end_search_s},
            {"clear_unresolved", o.swaps.clear_unresolved}}},
          {"gaps",
           {{"enabled", o.gaps.enabled},
            {"spline_max_gap_s", o.gaps.spline_max_gap_s},
            {"rigid_max_gap_s", o.gaps.rigid_max_gap_s},
            {"spline_context_s", o.gaps.spline_context_s},
            {"rigid_min_neighbours", o.gaps.rigid_min_neighbours},
            {"rigid_reference_s", o.gaps.rigid_reference_s},
            {"rigid_smoothing_s", o.gaps.rigid_smoothing_s}}},
          {"lowpass",
           {{"enabled", o.lowpass.enabled},
            {"order", o.lowpass.order},
            {"cutoff_hz", o.lowpass.cutoff_hz}}},
          {"jitter_cutoff_hz", o.jitter_cutoff_hz}};
}

}  // namespace

double residual_jitter_mm(const io::MarkerTrajectories& trajectories, int marker,
                          double cutoff_hz) {
  if (marker < 0 || marker >= trajectories.num_markers()) {
    throw std::invalid_argument("residual_jitter_mm: marker " + std::to_string(marker) +
                                " out of range (" + std::to_string(trajectories.num_markers()) +
                                " markers)");
  }
  if (trajectories.positions.cols() != 3 * static_cast<Eigen::Index>(trajectories.num_markers())) {
    throw std::invalid_argument("residual_jitter_mm: positions is not T x 3M");
  }
  return jitter_squares(trajectories, marker, jitter_cutoff(cutoff_hz, trajectories.rate_hz))
      .rms_mm();
}

nlohmann::json CleanReport::to_json() const {
  nlohmann::json j;
  j["options"] = options_json(options);
  j["rate_hz"] = rate_hz;
  j["frames"] = frames;
  j["cutoff_hz"] = cutoff_hz;
  auto label = [&](int m) {
    return m >= 0 && m < static_cast<int>(markers.size()) ? markers[static_cast<size_t>(m)].label
                                                          : std::to_string(m);
  };
  j["markers"] = nlohmann::json::array();
  for (const MarkerCleanEntry& e : markers) j["markers"].push_back(entry_json(e, true));
  j["totals"] = entry_json(totals, false);
  j["swaps"] = nlohmann::json::array();
  for (const SwapEvent& s : swaps) {
    j["swaps"].push_back({{"a", label(s.marker_a)},
                          {"b", label(s.marker_b)},
                          {"first_frame", s.first_frame},
                          {"last_frame", s.last_frame}});
  }
  j["ghosts"] = nlohmann::json::array();
  for (const GhostRun& g : ghosts) {
    j["ghosts"].push_back({{"marker", label(g.marker)},
                           {"first_frame", g.first_frame},
                           {"last_frame", g.last_frame}});
  }
  j["gaps_left"] = nlohmann::json::array();
  for (const Gap& g : gaps_left) {
    j["gaps_left"].push_back({{"marker", label(g.marker)},
                              {"first_frame", g.first_frame},
                              {"last_frame", g.last_frame},
                              {"reason", gap_outcome_name(g.outcome)}});
  }
  return j;
}

CleanReport clean_markers(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                          const CleanOptions& options) {
  if (trajectories == nullptr) throw std::invalid_argument("clean_markers: no trajectories");
  const int markers = trajectories->num_markers();
  if (trajectories->positions.cols() != 3 * static_cast<Eigen::Index>(markers)) {
    throw std::invalid_argument("clean_markers: positions has " +
                                std::to_string(trajectories->positions.cols()) + " columns for " +
                                std::to_string(markers) + " markers (needs 3 per marker)");
  }
  if (segment.size() != static_cast<size_t>(markers)) {
    throw std::invalid_argument("clean_markers: segment has " + std::to_string(segment.size()) +
                                " entries for " + std::to_string(markers) + " markers");
  }
  if (!(trajectories->rate_hz > 0.0) || !std::isfinite(trajectories->rate_hz)) {
    throw std::invalid_argument("clean_markers: rate_hz must be a positive number, got " +
                                std::to_string(trajectories->rate_hz));
  }
  // A sample is a gap in all three coordinates or a number in all three.
  const motion::RowMatrixXd& p = trajectories->positions;
  for (Eigen::Index t = 0; t < p.rows(); ++t) {
    for (int m = 0; m < markers; ++m) {
      const int nan =
          std::isnan(p(t, 3 * m)) + std::isnan(p(t, 3 * m + 1)) + std::isnan(p(t, 3 * m + 2));
      const bool finite = std::isfinite(p(t, 3 * m)) && std::isfinite(p(t, 3 * m + 1)) &&
                          std::isfinite(p(t, 3 * m + 2));
      if (nan != 3 && !finite) {
        throw std::invalid_argument("clean_markers: marker " + std::to_string(m) + " (" +
                                    trajectories->labels[static_cast<size_t>(m)] + ") at row " +
                                    std::to_string(t) +
                                    " is neither a gap (NaN x, y, z) nor three finite numbers");
      }
    }
  }
  // Every option is checked before anything is changed.
  CleanReport report;
  report.options = options;
  report.rate_hz = trajectories->rate_hz;
  report.frames = trajectories->num_frames();
  if (options.swaps.enabled) validate(options.swaps);
  if (options.gaps.enabled) validate(options.gaps);
  if (options.lowpass.enabled)
    report.cutoff_hz = lowpass_cutoff_hz(options.lowpass, report.rate_hz);
  const double jitter_hz = jitter_cutoff(options.jitter_cutoff_hz, report.rate_hz);

  std::vector<SquareSum> before(static_cast<size_t>(markers));
  report.markers.resize(static_cast<size_t>(markers));
  for (int m = 0; m < markers; ++m) {
    MarkerCleanEntry& e = report.markers[static_cast<size_t>(m)];
    e.label = trajectories->labels[static_cast<size_t>(m)];
    e.segment = segment[static_cast<size_t>(m)];
    e.samples_missing_before = missing(*trajectories, m);
    before[static_cast<size_t>(m)] = jitter_squares(*trajectories, m, jitter_hz);
  }

  if (options.swaps.enabled) {
    const SwapReport swaps = repair_swaps(trajectories, segment, options.swaps);
    for (int m = 0; m < markers; ++m) {
      MarkerCleanEntry& e = report.markers[static_cast<size_t>(m)];
      e.swap_events = swaps.swap_events[static_cast<size_t>(m)];
      e.frames_swapped = swaps.frames_swapped[static_cast<size_t>(m)];
      e.ghost_runs = swaps.ghost_runs[static_cast<size_t>(m)];
      e.frames_cleared = swaps.ghosts_cleared ? swaps.ghost_frames[static_cast<size_t>(m)] : 0;
    }
    report.swaps = swaps.swaps;
    report.ghosts = swaps.ghosts;
  }
  if (options.gaps.enabled) {
    const GapReport gaps = fill_gaps(trajectories, segment, options.gaps);
    for (int m = 0; m < markers; ++m) {
      MarkerCleanEntry& e = report.markers[static_cast<size_t>(m)];
      const size_t i = static_cast<size_t>(m);
      e.gaps_found = gaps.gaps_found[i];
      e.gaps_spline = gaps.gaps_spline[i];
      e.frames_spline = gaps.frames_spline[i];
      e.gaps_rigid = gaps.gaps_rigid[i];
      e.frames_rigid = gaps.frames_rigid[i];
      e.gaps_left = gaps.gaps_left[i];
      e.frames_left = gaps.frames_left[i];
    }
    for (const Gap& g : gaps.gaps) {
      if (g.outcome != GapOutcome::kSpline && g.outcome != GapOutcome::kRigid)
        report.gaps_left.push_back(g);
    }
  } else {
    for (const Gap& g : find_gaps(*trajectories)) {
      MarkerCleanEntry& e = report.markers[static_cast<size_t>(g.marker)];
      ++e.gaps_found;
      ++e.gaps_left;
      e.frames_left += g.frames();
      report.gaps_left.push_back(g);
    }
  }
  if (options.lowpass.enabled) lowpass_markers(trajectories, options.lowpass);

  SquareSum pooled_before, pooled_after;
  MarkerCleanEntry& tot = report.totals;
  tot.label = "totals";
  for (int m = 0; m < markers; ++m) {
    MarkerCleanEntry& e = report.markers[static_cast<size_t>(m)];
    e.samples_missing_after = missing(*trajectories, m);
    const SquareSum after = jitter_squares(*trajectories, m, jitter_hz);
    e.jitter_before_mm = before[static_cast<size_t>(m)].rms_mm();
    e.jitter_after_mm = after.rms_mm();
    pooled_before.sum += before[static_cast<size_t>(m)].sum;
    pooled_before.count += before[static_cast<size_t>(m)].count;
    pooled_after.sum += after.sum;
    pooled_after.count += after.count;
    tot.samples_missing_before += e.samples_missing_before;
    tot.samples_missing_after += e.samples_missing_after;
    tot.gaps_found += e.gaps_found;
    tot.gaps_spline += e.gaps_spline;
    tot.frames_spline += e.frames_spline;
    tot.gaps_rigid += e.gaps_rigid;
    tot.frames_rigid += e.frames_rigid;
    tot.gaps_left += e.gaps_left;
    tot.frames_left += e.frames_left;
    tot.swap_events += e.swap_events;
    tot.frames_swapped += e.frames_swapped;
    tot.ghost_runs += e.ghost_runs;
    tot.frames_cleared += e.frames_cleared;
  }
  tot.jitter_before_mm = pooled_before.rms_mm();
  tot.jitter_after_mm = pooled_after.rms_mm();
  return report;
}

}  // namespace sh::mocap
