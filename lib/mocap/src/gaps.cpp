#include "sh/mocap/gaps.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace sh::mocap {
namespace {

void check_inputs(const io::MarkerTrajectories& trajectories, const std::vector<int>& segment,
                  const GapFillOptions& options) {
  const int markers = trajectories.num_markers();
  if (trajectories.positions.cols() != 3 * static_cast<Eigen::Index>(markers)) {
    throw std::invalid_argument("fill_gaps: positions has " +
                                std::to_string(trajectories.positions.cols()) + " columns for " +
                                std::to_string(markers) + " markers (needs 3 per marker)");
  }
  if (segment.size() != static_cast<size_t>(markers)) {
    throw std::invalid_argument("fill_gaps: segment has " + std::to_string(segment.size()) +
                                " entries for " + std::to_string(markers) + " markers");
  }
  if (!(trajectories.rate_hz > 0.0) || !std::isfinite(trajectories.rate_hz)) {
    throw std::invalid_argument("fill_gaps: rate_hz must be a positive number, got " +
                                std::to_string(trajectories.rate_hz));
  }
  validate(options);
}

// The least-squares cubic through up to `context` valid samples on each side of the gap, in
// the gap; with fewer than two samples on a side, the straight line between the end samples.
void spline_fill(motion::RowMatrixXd* positions, int marker, int g0, int g1, int context) {
  motion::RowMatrixXd& p = *positions;
  const int a = g0 - 1, b = g1 + 1;
  int before = 1;  // valid samples a, a-1, ...
  while (before < context && a - before >= 0 && !std::isnan(p(a - before, 3 * marker))) ++before;
  int after = 1;
  while (after < context && b + after < p.rows() && !std::isnan(p(b + after, 3 * marker))) ++after;
  if (before < 2 || after < 2) {
    const Eigen::Vector3d p0 = p.block<1, 3>(a, 3 * marker).transpose();
    const Eigen::Vector3d p1 = p.block<1, 3>(b, 3 * marker).transpose();
    for (int t = g0; t <= g1; ++t) {
      const double w = static_cast<double>(t - a) / (b - a);
      p.block<1, 3>(t, 3 * marker) = ((1.0 - w) * p0 + w * p1).transpose();
    }
    return;
  }
  // Time scaled to about [-1, 1] keeps the normal equations well conditioned.
  const double centre = 0.5 * (a + b), half = 0.5 * (b - a) + std::max(before, after);
  const int n = before + after;
  Eigen::MatrixXd basis(n, 4), samples(n, 3);
  int row = 0;
  auto add = [&](int t) {
    const double u = (t - centre) / half;
    basis.row(row) << 1.0, u, u * u, u * u * u;
    samples.row(row) = p.block<1, 3>(t, 3 * marker);
    ++row;
  };
  for (int t = a - before + 1; t <= a; ++t) add(t);
  for (int t = b; t < b + after; ++t) add(t);
  const Eigen::MatrixXd coefficients = basis.colPivHouseholderQr().solve(samples);  // 4 x 3
  for (int t = g0; t <= g1; ++t) {
    const double u = (t - centre) / half;
    const Eigen::RowVector4d at(1.0, u, u * u, u * u * u);
    p.block<1, 3>(t, 3 * marker) = at * coefficients;
  }
}

// Replaces rows [g0, g1] of the marker by a local quadratic least-squares fit over the valid
// samples within `half` frames (the fill and the samples beside it): a rigid fill carries the
// neighbours' frame-to-frame noise, magnified by the lever arm from their centroid.
void smooth_fill(motion::RowMatrixXd* positions, int marker, int g0, int g1, int half,
                 std::vector<Eigen::Vector3d>* scratch) {
  motion::RowMatrixXd& p = *positions;
  scratch->assign(static_cast<size_t>(g1 - g0 + 1), Eigen::Vector3d::Zero());
  const int frames = static_cast<int>(p.rows());
  for (int t = g0; t <= g1; ++t) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d rhs = Eigen::Matrix3d::Zero();  // column per axis
    int n = 0;
    for (int s = std::max(0, t - half); s <= std::min(frames - 1, t + half); ++s) {
      if (std::isnan(p(s, 3 * marker))) continue;
      const double u = static_cast<double>(s - t) / half;
      const Eigen::Vector3d basis(1.0, u, u * u);
      normal += basis * basis.transpose();
      rhs += basis * p.block<1, 3>(s, 3 * marker);
      ++n;
    }
    Eigen::Vector3d& out = (*scratch)[static_cast<size_t>(t - g0)];
    out = p.block<1, 3>(t, 3 * marker).transpose();
    if (n >= 5) out = normal.ldlt().solve(rhs).row(0).transpose();
  }
  for (int t = g0; t <= g1; ++t) {
    p.block<1, 3>(t, 3 * marker) = (*scratch)[static_cast<size_t>(t - g0)].transpose();
  }
}

// The rotation and centroids of the least-squares rigid motion taking `from` onto `to` (Kabsch,
// by SVD); false when the points lie on a line (the rotation about it is then free).
struct RigidMotion {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d from_centre, to_centre;
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const {
    return rotation * (x - from_centre) + to_centre;
  }
};
bool fit_rigid(const Eigen::Ref<const Eigen::Matrix3Xd>& from,
               const Eigen::Ref<const Eigen::Matrix3Xd>& to, RigidMotion* out) {
  out->from_centre = from.rowwise().mean();
  out->to_centre = to.rowwise().mean();
  const Eigen::Matrix3d h =
      (from.colwise() - out->from_centre) * (to.colwise() - out->to_centre).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(svd.singularValues()(1) > 1e-3 * svd.singularValues()(0))) return false;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  out->rotation = svd.matrixV() * d * svd.matrixU().transpose();
  return true;
}

// The marker and its neighbours as one rigid shape, averaged over the reference frames of one
// side of a gap (each aligned onto the nearest by its neighbours), so that the noise of a single
// reference frame does not become a constant offset of the whole fill.
struct Template {
  std::vector<int> neighbours;  // seen in every reference frame used
  Eigen::Matrix3Xd points;      // their averaged positions
  Eigen::Vector3d marker;
};

class RigidFiller {
 public:
  RigidFiller(const motion::RowMatrixXd& p, const std::vector<uint8_t>& seen, int markers,
              int min_neighbours)
      : p_(p), seen_(seen), markers_(markers), min_(min_neighbours) {}

  bool seen(int t, int k) const { return seen_[static_cast<size_t>(t) * markers_ + k]; }
  Eigen::Vector3d at(int t, int k) const { return p_.block<1, 3>(t, 3 * k).transpose(); }

  // refs: frames where `marker` is seen, nearest to the gap first.
  bool build(int marker, const std::vector<int>& candidates, const std::vector<int>& refs,
             Template* out) {
    if (refs.empty()) return false;
    const int base = refs.front();
    out->neighbours.clear();
    for (int k : candidates) {
      if (seen(base, k)) out->neighbours.push_back(k);
    }
    const int n = static_cast<int>(out->neighbours.size());
    if (n < min_) return false;
    Eigen::Matrix3Xd base_points(3, n);
    for (int i = 0; i < n; ++i)
      base_points.col(i) = at(base, out->neighbours[static_cast<size_t>(i)]);
    out->points = base_points;
    out->marker = at(base, marker);
    int count = 1;
    Eigen::Matrix3Xd ref_points(3, n);
    for (size_t r = 1; r < refs.size(); ++r) {
      bool all = true;
      for (int i = 0; i < n && all; ++i) {
        const int k = out->neighbours[static_cast<size_t>(i)];
        all = seen(refs[r], k);
        if (all) ref_points.col(i) = at(refs[r], k);
      }
      RigidMotion motion;
      if (!all || !fit_rigid(ref_points, base_points, &motion)) continue;
      for (int i = 0; i < n; ++i) out->points.col(i) += motion.apply(ref_points.col(i));
      out->marker += motion.apply(at(refs[r], marker));
      ++count;
    }
    out->points /= count;
    out->marker /= count;
    return true;
  }

  // The template's marker carried into frame t by the neighbours seen there.
  bool carry(const Template& tpl, int t, Eigen::Vector3d* out) {
    const int n = static_cast<int>(tpl.neighbours.size());
    from_.resize(3, n);
    to_.resize(3, n);
    int used = 0;
    for (int i = 0; i < n; ++i) {
      const int k = tpl.neighbours[static_cast<size_t>(i)];
      if (!seen(t, k)) continue;
      from_.col(used) = tpl.points.col(i);
      to_.col(used) = at(t, k);
      ++used;
    }
    RigidMotion motion;
    if (used < min_ || !fit_rigid(from_.leftCols(used), to_.leftCols(used), &motion)) return false;
    *out = motion.apply(tpl.marker);
    return true;
  }

 private:
  const motion::RowMatrixXd& p_;
  const std::vector<uint8_t>& seen_;
  int markers_, min_;
  Eigen::Matrix3Xd from_, to_;
};

}  // namespace

void validate(const GapFillOptions& options) {
  for (double v : {options.spline_max_gap_s, options.rigid_max_gap_s, options.spline_context_s,
                   options.rigid_reference_s, options.rigid_smoothing_s}) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(
          "gap filling: every *_s option must be a number >= 0 (seconds), got " +
          std::to_string(v));
    }
  }
  if (options.rigid_min_neighbours < 3) {
    throw std::invalid_argument(
        "gap filling: rigid_min_neighbours must be >= 3 (a rigid motion "
        "needs 3), got " +
        std::to_string(options.rigid_min_neighbours));
  }
}

const char* gap_outcome_name(GapOutcome outcome) {
  switch (outcome) {
    case GapOutcome::kSpline:
      return "spline";
    case GapOutcome::kRigid:
      return "rigid";
    case GapOutcome::kLeftTooLong:
      return "too_long";
    case GapOutcome::kLeftTooFewNeighbours:
      return "too_few_neighbours";
  }
  return "?";
}

std::vector<Gap> find_gaps(const io::MarkerTrajectories& trajectories) {
  std::vector<Gap> gaps;
  const int frames = trajectories.num_frames();
  for (int m = 0; m < trajectories.num_markers(); ++m) {
    int t = 0;
    while (t < frames) {
      if (trajectories.valid(t, m)) {
        ++t;
        continue;
      }
      Gap gap;
      gap.marker = m;
      gap.first_frame = t;
      while (t < frames && !trajectories.valid(t, m)) ++t;
      gap.last_frame = t - 1;
      gaps.push_back(gap);
    }
  }
  return gaps;
}

GapReport fill_gaps(io::MarkerTrajectories* trajectories, const std::vector<int>& segment,
                    const GapFillOptions& options) {
  if (trajectories == nullptr) throw std::invalid_argument("fill_gaps: no trajectories");
  check_inputs(*trajectories, segment, options);
  const int markers = trajectories->num_markers();
  const int frames = trajectories->num_frames();
  motion::RowMatrixXd& p = trajectories->positions;
  const double rate = trajectories->rate_hz;
  // The slack keeps e.g. 0.5 s x 120 Hz = 60 frames at 60 despite rounding.
  const int spline_max = static_cast<int>(std::floor(options.spline_max_gap_s * rate + 1e-6));
  const int rigid_max = static_cast<int>(std::floor(options.rigid_max_gap_s * rate + 1e-6));
  const int smoothing_half = static_cast<int>(std::lround(options.rigid_smoothing_s * rate));
  const int spline_context =
      std::max(2, static_cast<int>(std::lround(options.spline_context_s * rate)));
  const int ref_count =
      std::max(1, static_cast<int>(std::lround(options.rigid_reference_s * rate)));

  GapReport report;
  report.gaps = find_gaps(*trajectories);
  for (auto* v : {&report.gaps_found, &report.gaps_spline, &report.gaps_rigid, &report.gaps_left,
                  &report.frames_spline, &report.frames_rigid, &report.frames_left}) {
    v->assign(static_cast<size_t>(markers), 0);
  }

  // Pass 1: splines.
  std::vector<Gap*> pending;
  for (Gap& gap : report.gaps) {
    const bool interior = gap.first_frame > 0 && gap.last_frame < frames - 1;
    if (interior && gap.frames() <= spline_max) {
      spline_fill(&p, gap.marker, gap.first_frame, gap.last_frame, spline_context);
      gap.outcome = GapOutcome::kSpline;
    } else {
      pending.push_back(&gap);
    }
  }

  // Pass 2: rigid fills, reading the data as it stands after the splines.
  std::vector<uint8_t> seen(static_cast<size_t>(frames) * markers);
  for (int t = 0; t < frames; ++t) {
    for (int m = 0; m < markers; ++m)
      seen[static_cast<size_t>(t) * markers + m] = !std::isnan(p(t, 3 * m));
  }
  std::vector<std::vector<int>> neighbours(static_cast<size_t>(markers));
  for (int m = 0; m < markers; ++m) {
    if (segment[static_cast<size_t>(m)] < 0) continue;
    for (int k = 0; k < markers; ++k) {
      if (k != m && segment[static_cast<size_t>(k)] == segment[static_cast<size_t>(m)]) {
        neighbours[static_cast<size_t>(m)].push_back(k);
      }
    }
  }
  RigidFiller filler(p, seen, markers, options.rigid_min_neighbours);
  Template templates[2];
  std::vector<Eigen::Vector3d> fill;
  std::vector<int> refs[2];
  for (Gap* gap : pending) {
    const int m = gap->marker;
    const std::vector<int>& nb = neighbours[static_cast<size_t>(m)];
    const bool too_long = gap->frames() > rigid_max;
    if (too_long || static_cast<int>(nb.size()) < options.rigid_min_neighbours) {
      gap->outcome = too_long ? GapOutcome::kLeftTooLong : GapOutcome::kLeftTooFewNeighbours;
      continue;
    }
    const int a = gap->first_frame - 1, b = gap->last_frame + 1;
    refs[0].clear();
    refs[1].clear();
    for (int r = a; r >= 0 && filler.seen(r, m) && static_cast<int>(refs[0].size()) < ref_count;
         --r) {
      refs[0].push_back(r);
    }
    for (int r = b; r < frames && filler.seen(r, m) && static_cast<int>(refs[1].size()) < ref_count;
         ++r) {
      refs[1].push_back(r);
    }
    bool built[2];
    for (int s = 0; s < 2; ++s) built[s] = filler.build(m, nb, refs[s], &templates[s]);
    fill.assign(static_cast<size_t>(gap->frames()), Eigen::Vector3d::Zero());
    bool ok = built[0] || built[1];
    for (int t = gap->first_frame; ok && t <= gap->last_frame; ++t) {
      Eigen::Vector3d side[2];
      bool have[2];
      for (int s = 0; s < 2; ++s) have[s] = built[s] && filler.carry(templates[s], t, &side[s]);
      Eigen::Vector3d& x = fill[static_cast<size_t>(t - gap->first_frame)];
      if (have[0] && have[1]) {
        const double w = static_cast<double>(t - a) / (b - a);
        x = (1.0 - w) * side[0] + w * side[1];
      } else if (have[0] || have[1]) {
        x = have[0] ? side[0] : side[1];
      } else {
        ok = false;
      }
    }
    if (!ok) {
      gap->outcome = GapOutcome::kLeftTooFewNeighbours;
      continue;
    }
    for (int t = gap->first_frame; t <= gap->last_frame; ++t) {
      p.block<1, 3>(t, 3 * m) = fill[static_cast<size_t>(t - gap->first_frame)].transpose();
    }
    if (smoothing_half >= 1)
      smooth_fill(&p, m, gap->first_frame, gap->last_frame, smoothing_half, &fill);
    gap->outcome = GapOutcome::kRigid;
  }

  for (const Gap& gap : report.gaps) {
    const size_t m = static_cast<size_t>(gap.marker);
    ++report.gaps_found[m];
    switch (gap.outcome) {
      case GapOutcome::kSpline:
        ++report.gaps_spline[m];
        report.frames_spline[m] += gap.frames();
        break;
      case GapOutcome::kRigid:
        ++report.gaps_rigid[m];
        report.frames_rigid[m] += gap.frames();
        break;
      default:
        ++report.gaps_left[m];
        report.frames_left[m] += gap.frames();
    }
  }
  return report;
}

}  // namespace sh::mocap
