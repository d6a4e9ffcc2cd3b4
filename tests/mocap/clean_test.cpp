// Marker cleaning: swap repair, gap filling, the zero-phase low-pass, resampling and the
// pipeline's report, on synthetic rigid segments with known truth and on the real Vicon file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "sh/io/c3d.h"
#include "sh/mocap/clean.h"
#include "sh/mocap/filter.h"
#include "sh/mocap/gaps.h"
#include "sh/mocap/swaps.h"
#include "sh/testing/testing.h"

namespace sh::mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNoise = 0.002;  // metres, per coordinate

// Three rigid segments of 4, 4 and 3 markers and one marker of unknown segment, moving by
// smooth rotations and translations; markers 0-3 on segment 0, 4-7 on 1, 8-10 on 2, 11 on -1.
struct Capture {
  io::MarkerTrajectories truth, noisy;
  std::vector<int> segment;
};

// Offsets chosen so that every two markers of a segment have clearly different distances to
// the others (an exchange of two markers of one segment is then visible).
const Eigen::Vector3d kShape[4] = {
    {0.0, 0.0, 0.0}, {0.20, 0.0, 0.0}, {0.0, 0.12, 0.0}, {0.05, 0.02, 0.10}};

Capture make_capture(double seconds = 20.0, double rate = 120.0, unsigned seed = 1) {
  const int frames = static_cast<int>(std::lround(seconds * rate));
  const int sizes[3] = {4, 4, 3};
  Capture c;
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k < sizes[s]; ++k) {
      c.segment.push_back(s);
      c.truth.labels.push_back("S" + std::to_string(s) + "M" + std::to_string(k));
    }
  }
  c.segment.push_back(-1);
  c.truth.labels.push_back("Loose");
  const int markers = static_cast<int>(c.segment.size());
  c.truth.descriptions.assign(static_cast<size_t>(markers), "");
  c.truth.rate_hz = rate;
  c.truth.source_units = "m";
  c.truth.positions.resize(frames, 3 * markers);
  for (int t = 0; t < frames; ++t) {
    const double time = t / rate;
    int m = 0;
    for (int s = 0; s < 3; ++s) {
      const Eigen::Vector3d centre(0.45 * s + 0.3 * std::sin(2 * kPi * 0.2 * time + s),
                                   0.1 * std::sin(2 * kPi * 0.35 * time + 2 * s),
                                   1.0 + 0.2 * std::sin(2 * kPi * 0.15 * time + 0.5 * s));
      const Eigen::Matrix3d rotation =
          (Eigen::AngleAxisd(0.8 * std::sin(2 * kPi * 0.25 * time + s), Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(0.5 * std::sin(2 * kPi * 0.4 * time), Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
      const double scale = 1.0 + 0.15 * s;
      for (int k = 0; k < sizes[s]; ++k, ++m)
        c.truth.set(t, m, centre + rotation * (scale * kShape[k]));
    }
    c.truth.set(t, m, Eigen::Vector3d(-0.4, 0.2 * std::sin(2 * kPi * 0.3 * time), 1.2));
  }
  c.noisy = c.truth;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kNoise);
  for (Eigen::Index i = 0; i < c.noisy.positions.size(); ++i)
    c.noisy.positions.data()[i] += noise(rng);
  return c;
}

void exchange(io::MarkerTrajectories* x, int a, int b, int first, int last) {
  for (int t = first; t <= last; ++t) {
    const Eigen::Vector3d pa = x->at(t, a);
    x->set(t, a, x->at(t, b));
    x->set(t, b, pa);
  }
}

// A ghost: marker m moved `by` metres away from the centroid of its segment's other markers.
void displace(io::MarkerTrajectories* x, const std::vector<int>& segment, int m, int first,
              int last, double by) {
  for (int t = first; t <= last; ++t) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    int n = 0;
    for (int k = 0; k < x->num_markers(); ++k) {
      if (k != m && segment[k] == segment[m]) {
        centroid += x->at(t, k);
        ++n;
      }
    }
    centroid /= n;
    x->set(t, m, x->at(t, m) + by * (x->at(t, m) - centroid).normalized());
  }
}

void clear(io::MarkerTrajectories* x, int m, int first, int last) {
  for (int t = first; t <= last; ++t) x->clear(t, m);
}

// RMS (metres) of the 3-D error against the truth over frames [first, last] of marker m.
double rms_error(const io::MarkerTrajectories& x, const io::MarkerTrajectories& truth, int m,
                 int first, int last) {
  double sum = 0.0;
  for (int t = first; t <= last; ++t) sum += (x.at(t, m) - truth.at(t, m)).squaredNorm();
  return std::sqrt(sum / (last - first + 1));
}

// RMS error over every valid sample of every marker.
double rms_error_all(const io::MarkerTrajectories& x, const io::MarkerTrajectories& truth) {
  double sum = 0.0;
  long n = 0;
  for (int t = 0; t < x.num_frames(); ++t) {
    for (int m = 0; m < x.num_markers(); ++m) {
      if (!x.valid(t, m)) continue;
      sum += (x.at(t, m) - truth.at(t, m)).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

bool all_equal(const io::MarkerTrajectories& a, const io::MarkerTrajectories& b) {
  for (Eigen::Index i = 0; i < a.positions.size(); ++i) {
    const double x = a.positions.data()[i], y = b.positions.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

// ----------------------------------------------------------------------------------------------
// Swaps

TEST(SwapRepair, FindsInjectedSwapsExactlyAndRestoresTheLabels) {
  const Capture c = make_capture();
  io::MarkerTrajectories x = c.noisy;
  exchange(&x, 1, 5, 400, 639);    // segments 0 and 1
  exchange(&x, 8, 9, 1500, 1619);  // within segment 2 (3 markers)
  const SwapReport r = repair_swaps(&x, c.segment);
  ASSERT_EQ(r.swaps.size(), 2u);
  EXPECT_EQ(r.swaps[0].marker_a, 1);
  EXPECT_EQ(r.swaps[0].marker_b, 5);
  EXPECT_EQ(r.swaps[0].first_frame, 400);
  EXPECT_EQ(r.swaps[0].last_frame, 639);
  EXPECT_EQ(r.swaps[1].marker_a, 8);
  EXPECT_EQ(r.swaps[1].marker_b, 9);
  EXPECT_EQ(r.swaps[1].first_frame, 1500);
  EXPECT_EQ(r.swaps[1].last_frame, 1619);
  EXPECT_TRUE(all_equal(x, c.noisy)) << "the exchanged samples are put back exactly";
  EXPECT_TRUE(r.ghosts.empty());
  EXPECT_EQ(r.swap_events[1], 1);
  EXPECT_EQ(r.swap_events[5], 1);
  EXPECT_EQ(r.frames_swapped[5], 240);
  EXPECT_EQ(r.frames_swapped[9], 120);
  EXPECT_EQ(r.swap_events[0], 0);
}

// Labels swap while one of the two markers is occluded for a while: one event, the gap moving
// with the label.
TEST(SwapRepair, RunContinuesAcrossAnOcclusion) {
  Capture c = make_capture(10.0);
  clear(&c.noisy, 5, 500, 509);
  io::MarkerTrajectories x = c.noisy;
  exchange(&x, 1, 5, 400, 639);
  const SwapReport r = repair_swaps(&x, c.segment);
  ASSERT_EQ(r.swaps.size(), 1u);
  EXPECT_EQ(r.swaps[0].first_frame, 400);
  EXPECT_EQ(r.swaps[0].last_frame, 639);
  EXPECT_TRUE(r.ghosts.empty());
  EXPECT_TRUE(all_equal(x, c.noisy));
}

TEST(SwapRepair, CleanDataIsLeftAlone) {
  const Capture c = make_capture(10.0);
  io::MarkerTrajectories x = c.noisy;
  const SwapReport r = repair_swaps(&x, c.segment);
  EXPECT_TRUE(r.swaps.empty());
  EXPECT_TRUE(r.ghosts.empty());
  EXPECT_TRUE(all_equal(x, c.noisy));
}

TEST(SwapRepair, ReferenceDistancesAreTheRigidOnes) {
  const Capture c = make_capture(5.0);
  const Eigen::MatrixXd d = reference_distances(c.noisy, c.segment);
  EXPECT_NEAR(d(0, 1), 0.20, 0.002);
  EXPECT_NEAR(d(4, 5), 0.20 * 1.15, 0.002);
  EXPECT_TRUE(std::isnan(d(0, 4))) << "different segments";
  EXPECT_TRUE(std::isnan(d(0, 11))) << "unknown segment";
}

// Two segments pass so that markers a1 and b1 cross; the labels switch at frame 122, when the
// two are 1.7 cm apart (closer than the tolerance, so no distance check sees it there): the jump
// signature puts the start of the run there.
TEST(SwapRepair, JumpSignaturePlacesTheEndsTheDistancesCannotSee) {
  const double rate = 120.0, v = 0.5;
  const int frames = 400;
  const Eigen::Vector3d a_shape[3] = {{0, 0, 0}, {0.1, 0.1, 0}, {-0.1, 0.05, 0.1}};
  const Eigen::Vector3d b_shape[3] = {{0, 0, 0}, {0.1, -0.1, 0.08}, {-0.1, -0.05, -0.1}};
  io::MarkerTrajectories x;
  x.labels = {"a1", "a2", "a3", "b1", "b2", "b3"};
  x.descriptions.assign(6, "");
  x.rate_hz = rate;
  x.positions.resize(frames, 18);
  for (int t = 0; t < frames; ++t) {
    const double y = v * (t - 120) / rate;
    for (int k = 0; k < 3; ++k) {
      x.set(t, k, Eigen::Vector3d(0, y, 1) + a_shape[k]);
      x.set(t, 3 + k, Eigen::Vector3d(0, -y, 1) + b_shape[k]);
    }
  }
  const std::vector<int> segment = {0, 0, 0, 1, 1, 1};
  const io::MarkerTrajectories truth = x;
  exchange(&x, 0, 3, 122, 300);
  io::MarkerTrajectories blind = x;
  const SwapReport r = repair_swaps(&x, segment);
  ASSERT_EQ(r.swaps.size(), 1u);
  EXPECT_EQ(r.swaps[0].first_frame, 122);
  EXPECT_EQ(r.swaps[0].last_frame, 300);
  EXPECT_TRUE(all_equal(x, truth));

  SwapOptions no_search;
  no_search.end_search_s = 0.0;
  const SwapReport r2 = repair_swaps(&blind, segment, no_search);
  ASSERT_EQ(r2.swaps.size(), 1u);
  EXPECT_GT(r2.swaps[0].first_frame, 122) << "the distances alone find the run late";
  EXPECT_EQ(r2.swaps[0].last_frame, 300);
}

TEST(SwapRepair, GhostsAreClearedAndTwoGhostsDoNotCondemnTheirSegment) {
  const Capture c = make_capture(10.0);
  io::MarkerTrajectories x = c.noisy;
  displace(&x, c.segment, 3, 1000, 1010, 0.1);
  displace(&x, c.segment, 4, 700, 704, 0.08);
  displace(&x, c.segment, 6, 700, 704, 0.09);
  io::MarkerTrajectories kept = x;
  const SwapReport r = repair_swaps(&x, c.segment);
  EXPECT_TRUE(r.swaps.empty());
  ASSERT_EQ(r.ghosts.size(), 3u);
  EXPECT_EQ(r.ghosts[0].marker, 3);
  EXPECT_EQ(r.ghosts[0].first_frame, 1000);
  EXPECT_EQ(r.ghosts[0].last_frame, 1010);
  EXPECT_EQ(r.ghosts[1].marker, 4);
  EXPECT_EQ(r.ghosts[1].first_frame, 700);
  EXPECT_EQ(r.ghosts[1].last_frame, 704);
  EXPECT_EQ(r.ghosts[2].marker, 6);
  EXPECT_EQ(r.ghost_frames[3], 11);
  EXPECT_EQ(r.ghost_frames[5], 0);
  EXPECT_EQ(r.ghost_frames[7], 0);
  EXPECT_TRUE(r.ghosts_cleared);
  EXPECT_FALSE(x.valid(1005, 3));
  EXPECT_TRUE(x.valid(1005, 2));
  EXPECT_TRUE(x.valid(702, 5));

  SwapOptions report_only;
  report_only.clear_unresolved = false;
  const SwapReport r2 = repair_swaps(&kept, c.segment, report_only);
  EXPECT_EQ(r2.ghosts.size(), 3u);
  EXPECT_FALSE(r2.ghosts_cleared);
  EXPECT_TRUE(kept.valid(1005, 3));
}

TEST(SwapRepair, RejectsBadInput) {
  Capture c = make_capture(1.0);
  std::vector<int> short_segment(c.segment.begin(), c.segment.end() - 1);
  EXPECT_THROW(repair_swaps(&c.noisy, short_segment), std::invalid_argument);
  SwapOptions bad;
  bad.tolerance_m = 0.0;
  EXPECT_THROW(repair_swaps(&c.noisy, c.segment, bad), std::invalid_argument);
  EXPECT_THROW(repair_swaps(nullptr, c.segment), std::invalid_argument);
}

// ----------------------------------------------------------------------------------------------
// Gaps

// Over ten noise draws, so that no threshold holds by the luck of one.
TEST(GapFill, ShortGapBySplineLongOnesByRigidFill) {
  double sum[4] = {0, 0, 0, 0}, worst[4] = {0, 0, 0, 0};
  const int seeds = 10;
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    const Capture c = make_capture(20.0, 120.0, seed);
    io::MarkerTrajectories x = c.noisy;
    clear(&x, 0, 600, 604);    // 5 frames: spline
    clear(&x, 1, 800, 829);    // 30 frames: rigid
    clear(&x, 5, 1200, 1259);  // 60 frames = 0.5 s: rigid, just
    clear(&x, 11, 300, 307);   // unknown segment, 8 frames: spline
    const GapReport r = fill_gaps(&x, c.segment);
    ASSERT_EQ(r.gaps.size(), 4u);
    EXPECT_EQ(r.gaps[0].outcome, GapOutcome::kSpline);
    EXPECT_EQ(r.gaps[1].outcome, GapOutcome::kRigid);
    EXPECT_EQ(r.gaps[2].outcome, GapOutcome::kRigid);
    EXPECT_EQ(r.gaps[3].outcome, GapOutcome::kSpline);
    EXPECT_EQ(r.gaps_found[1], 1);
    EXPECT_EQ(r.gaps_rigid[1], 1);
    EXPECT_EQ(r.frames_rigid[5], 60);
    EXPECT_EQ(r.frames_spline[0], 5);
    const double error[4] = {
        rms_error(x, c.truth, 0, 600, 604), rms_error(x, c.truth, 11, 300, 307),
        rms_error(x, c.truth, 1, 800, 829), rms_error(x, c.truth, 5, 1200, 1259)};
    for (int k = 0; k < 4; ++k) {
      sum[k] += error[k];
      worst[k] = std::max(worst[k], error[k]);
    }
    EXPECT_LT(error[0], 0.003) << "seed " << seed;
    EXPECT_LT(error[1], 0.0035) << "seed " << seed;
    EXPECT_LT(error[2], 0.005) << "seed " << seed;
    EXPECT_LT(error[3], 0.005) << "seed " << seed;
    // The blended fill meets the samples at both ends: the steps into and out of the gap are of
    // the size of the noise (3.5 mm RMS per sample), not of a fill offset.
    EXPECT_LT((x.at(1200, 5) - x.at(1199, 5)).norm(), 0.015);
    EXPECT_LT((x.at(1260, 5) - x.at(1259, 5)).norm(), 0.015);
    for (int t = 0; t < x.num_frames(); ++t) {
      for (int m = 0; m < x.num_markers(); ++m) ASSERT_TRUE(x.valid(t, m)) << t << " " << m;
    }
  }
  std::printf(
      "fill RMS error over %d draws of 2 mm noise (mean / worst): spline 5 frames %.2f / %.2f mm, "
      "8 frames %.2f / %.2f mm; rigid 30 frames %.2f / %.2f mm, 60 frames %.2f / %.2f mm\n",
      seeds, 1e3 * sum[0] / seeds, 1e3 * worst[0], 1e3 * sum[1] / seeds, 1e3 * worst[1],
      1e3 * sum[2] / seeds, 1e3 * worst[2], 1e3 * sum[3] / seeds, 1e3 * worst[3]);
}

TEST(GapFill, GapsThatCannotBeFilledAreLeftAndReported) {
  const Capture c = make_capture(10.0);
  io::MarkerTrajectories x = c.noisy;
  clear(&x, 8, 300, 339);  // segment 2 has 3 markers: 2 neighbours only
  clear(&x, 0, 500, 549);  // markers 0 and 2 missing together: 2 neighbours each
  clear(&x, 2, 500, 549);
  clear(&x, 4, 700, 789);  // 90 frames = 0.75 s: too long
  clear(&x, 11, 0, 4);     // unknown segment at the clip's start: no spline, no rigid fill
  const GapReport r = fill_gaps(&x, c.segment);
  ASSERT_EQ(r.gaps.size(), 5u);
  for (const Gap& g : r.gaps) {
    const GapOutcome want =
        g.marker == 4 ? GapOutcome::kLeftTooLong : GapOutcome::kLeftTooFewNeighbours;
    EXPECT_EQ(g.outcome, want) << "marker " << g.marker << ": " << gap_outcome_name(g.outcome);
  }
  EXPECT_EQ(r.gaps_left[8], 1);
  EXPECT_EQ(r.frames_left[8], 40);
  EXPECT_EQ(r.frames_left[4], 90);
  EXPECT_EQ(r.frames_left[11], 5);
  EXPECT_FALSE(x.valid(320, 8));
  EXPECT_FALSE(x.valid(520, 0));
  EXPECT_FALSE(x.valid(2, 11));
}

TEST(GapFill, GapAtTheClipStartIsFilledRigidlyFromOneSide) {
  const Capture c = make_capture(5.0);
  io::MarkerTrajectories x = c.noisy;
  clear(&x, 2, 0, 19);
  const GapReport r = fill_gaps(&x, c.segment);
  ASSERT_EQ(r.gaps.size(), 1u);
  EXPECT_EQ(r.gaps[0].outcome, GapOutcome::kRigid);
  EXPECT_LT(rms_error(x, c.truth, 2, 0, 19), 0.005);
}

TEST(GapFill, NoiseFreeRigidFillIsExact) {
  const Capture c = make_capture(5.0);
  io::MarkerTrajectories x = c.truth;
  clear(&x, 6, 200, 259);
  io::MarkerTrajectories smoothed = x;
  GapFillOptions unsmoothed;
  unsmoothed.rigid_smoothing_s = 0.0;
  fill_gaps(&x, c.segment, unsmoothed);
  EXPECT_LT(rms_error(x, c.truth, 6, 200, 259), 1e-9);
  fill_gaps(&smoothed, c.segment);
  EXPECT_LT(rms_error(smoothed, c.truth, 6, 200, 259), 1e-6)
      << "the smoothing bends smooth motion little";
}

TEST(GapFill, RejectsBadInput) {
  Capture c = make_capture(1.0);
  EXPECT_THROW(fill_gaps(&c.noisy, {0, 1}), std::invalid_argument);
  GapFillOptions bad;
  bad.rigid_min_neighbours = 2;
  EXPECT_THROW(fill_gaps(&c.noisy, c.segment, bad), std::invalid_argument);
  c.noisy.rate_hz = 0.0;
  EXPECT_THROW(fill_gaps(&c.noisy, c.segment), std::invalid_argument);
}

// ----------------------------------------------------------------------------------------------
// Low-pass

// Amplitude and phase (radians) of the sinusoid at f in x, by least squares over [first, last).
void fit_sinusoid(const Eigen::VectorXd& x, double f, double rate, int first, int last,
                  double* amplitude, double* phase) {
  Eigen::MatrixXd a(last - first, 2);
  Eigen::VectorXd y(last - first);
  for (int i = first; i < last; ++i) {
    a(i - first, 0) = std::sin(2 * kPi * f * i / rate);
    a(i - first, 1) = std::cos(2 * kPi * f * i / rate);
    y(i - first) = x(i);
  }
  const Eigen::Vector2d c = a.colPivHouseholderQr().solve(y);
  *amplitude = c.norm();
  *phase = std::atan2(c(1), c(0));
}

TEST(Lowpass, DesignHasUnitDcGainAndHalfPowerAtTheCutoff) {
  for (int n = 1; n <= 8; ++n) {
    const std::vector<Biquad> s = butterworth_lowpass(n, 10.0, 120.0);
    EXPECT_EQ(static_cast<int>(s.size()), (n + 1) / 2);
    EXPECT_NEAR(response_magnitude(s, 0.0, 120.0), 1.0, 1e-12) << n;
    EXPECT_NEAR(response_magnitude(s, 10.0, 120.0), 1.0 / std::sqrt(2.0), 1e-12) << n;
    EXPECT_NEAR(response_magnitude(s, 60.0, 120.0), 0.0, 1e-9) << "bilinear zero at Nyquist";
  }
}

TEST(Lowpass, FrequencyResponseOfTheZeroPhaseFilter) {
  const double rate = 120.0, cutoff = 10.0;
  const int n = 3600;  // 30 s
  const std::vector<Biquad> design = butterworth_lowpass(2, cutoff, rate);
  struct Case {
    double f, want;
  };
  // The forward and backward passes square the single pass: 1/sqrt(2) at the cut-off -> 1/2.
  const Case cases[] = {{1.0, std::pow(response_magnitude(design, 1.0, rate), 2)},
                        {cutoff, 0.5},
                        {50.0, std::pow(response_magnitude(design, 50.0, rate), 2)}};
  for (const Case& k : cases) {
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x(i) = std::cos(2 * kPi * k.f * i / rate + 0.3);
    const Eigen::VectorXd y = zero_phase_lowpass(x, 4, cutoff, rate);
    double amp_in, phase_in, amp_out, phase_out;
    fit_sinusoid(x, k.f, rate, 240, n - 240, &amp_in, &phase_in);
    fit_sinusoid(y, k.f, rate, 240, n - 240, &amp_out, &phase_out);
    const double gain = amp_out / amp_in;
    EXPECT_NEAR(gain, k.want, 1e-3) << k.f << " Hz";
    if (k.f < 20) {
      EXPECT_NEAR(phase_out, phase_in, 1e-3) << "no phase shift at " << k.f << " Hz";
    }
    if (k.f == 1.0) {
      EXPECT_LT(std::abs(gain - 1.0), 0.01);
    } else if (k.f == cutoff) {
      EXPECT_NEAR(gain, 0.5, 0.005);
    } else {
      EXPECT_LT(20 * std::log10(gain), -40.0);
    }
  }
  // Peaks stay where they were: a 1 Hz cosine peaks on every 120th sample.
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i)
    x(i) = std::cos(2 * kPi * i / rate) + 0.2 * std::sin(2 * kPi * 40.0 * i / rate);
  const Eigen::VectorXd y = zero_phase_lowpass(x, 4, cutoff, rate);
  for (int peak = 240; peak < n - 240; peak += 120) {
    EXPECT_GT(y(peak), y(peak - 1));
    EXPECT_GT(y(peak), y(peak + 1));
  }
}

TEST(Lowpass, EdgesPassStraightLinesAndShortRunsAreLeft) {
  Eigen::VectorXd line(50);
  for (int i = 0; i < 50; ++i) line(i) = 0.3 + 0.01 * i;
  // What is left is the start-up transient of a ramp after the padding: under a micrometre.
  EXPECT_LT((zero_phase_lowpass(line, 4, 6.0, 120.0) - line).cwiseAbs().maxCoeff(), 1e-6);
  Eigen::VectorXd flat = Eigen::VectorXd::Constant(20, 0.7);
  EXPECT_LT((zero_phase_lowpass(flat, 4, 6.0, 120.0) - flat).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::VectorXd tiny(2);
  tiny << 1.0, 5.0;
  EXPECT_EQ(zero_phase_lowpass(tiny, 4, 6.0, 120.0), tiny);

  io::MarkerTrajectories x;
  x.labels = {"m"};
  x.rate_hz = 100.0;
  x.positions = motion::RowMatrixXd::Constant(40, 3, std::nan(""));
  for (int t = 0; t < 2; ++t) x.set(t, 0, Eigen::Vector3d(1, 2, 3 + t));             // run of 2
  for (int t = 10; t < 40; ++t) x.set(t, 0, Eigen::Vector3d(t % 2, 0.0, 0.01 * t));  // run of 30
  const LowpassReport r = lowpass_markers(&x, {});
  EXPECT_EQ(r.runs_filtered, 1);
  EXPECT_EQ(r.samples_unfiltered, 2);
  EXPECT_DOUBLE_EQ(r.cutoff_hz, 10.0);
  EXPECT_EQ(x.at(1, 0), Eigen::Vector3d(1, 2, 4));
  EXPECT_FALSE(x.valid(5, 0));
  EXPECT_LT(std::abs(x.at(25, 0)(0) - 0.5), 0.05) << "the 50 Hz alternation is removed";
  EXPECT_NEAR(x.at(25, 0)(2), 0.25, 1e-9);
}

TEST(Lowpass, ReducesTheNoiseAgainstTheTruth) {
  const Capture c = make_capture();
  io::MarkerTrajectories x = c.noisy;
  const double before = rms_error_all(x, c.truth);
  lowpass_markers(&x, {});
  const double after = rms_error_all(x, c.truth);
  std::printf("noise RMS against the truth: %.2f mm raw, %.2f mm after the 10 Hz low-pass\n",
              1e3 * before, 1e3 * after);
  EXPECT_NEAR(before, kNoise * std::sqrt(3.0), 0.0002);
  EXPECT_LT(after, 0.55 * before);
}

TEST(Lowpass, RejectsCutoffsAtOrAboveNyquist) {
  LowpassOptions o;
  o.cutoff_hz = 60.0;
  EXPECT_THROW(lowpass_cutoff_hz(o, 120.0), std::invalid_argument);
  o.cutoff_hz = 0.0;
  EXPECT_DOUBLE_EQ(lowpass_cutoff_hz(o, 120.0), 10.0);
  EXPECT_DOUBLE_EQ(lowpass_cutoff_hz(o, 20.0), 8.0) << "automatic cut-off stays below Nyquist";
  o.order = 3;
  EXPECT_THROW(lowpass_cutoff_hz(o, 120.0), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(2, 10.0, 0.0), std::invalid_argument);
  Eigen::VectorXd bad = Eigen::VectorXd::Zero(10);
  bad(3) = std::nan("");
  EXPECT_THROW(zero_phase_lowpass(bad, 4, 5.0, 100.0), std::invalid_argument);
}

// ----------------------------------------------------------------------------------------------
// Resampling

TEST(Resample, To30FpsKeepsEveryFourthFrameAndGaps) {
  const Capture c = make_capture();
  io::MarkerTrajectories x = c.truth;
  clear(&x, 3, 100, 109);
  const io::MarkerTrajectories y = resample_markers(x, 30.0);
  EXPECT_EQ(y.num_frames(), c.truth.num_frames() / 4);
  EXPECT_EQ(y.rate_hz, 30.0);
  EXPECT_EQ(y.labels, x.labels);
  double worst = 0.0;
  for (int k = 0; k < y.num_frames(); ++k) {
    for (int m = 0; m < y.num_markers(); ++m) {
      const bool in_gap = m == 3 && 4 * k >= 100 && 4 * k <= 109;
      ASSERT_EQ(y.valid(k, m), !in_gap) << k << " " << m;
      if (!in_gap) worst = std::max(worst, (y.at(k, m) - c.truth.at(4 * k, m)).norm());
    }
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Resample, NonIntegerRatioInterpolatesTheTruth) {
  const Capture c = make_capture(5.0);
  io::MarkerTrajectories x = c.truth;
  clear(&x, 0, 100, 109);
  const io::MarkerTrajectories y = resample_markers(x, 50.0);  // 2.4 input frames per output frame
  EXPECT_EQ(y.num_frames(), static_cast<int>(std::floor(599 / 2.4)) + 1);
  // The truth at output time k/50 is the capture's formula; compare with a 1000 Hz capture.
  const Capture fine = make_capture(5.0, 1000.0);
  double worst = 0.0;
  for (int k = 0; k < y.num_frames(); ++k) {
    const int fine_t = k * 20;
    for (int m = 0; m < y.num_markers(); ++m) {
      const double s = k * 2.4;
      const bool near_gap = m == 0 && s > 99.0 && s < 110.0;
      if (near_gap) {
        EXPECT_FALSE(y.valid(k, m)) << "frame " << k << " has a neighbour in the gap";
        continue;
      }
      ASSERT_TRUE(y.valid(k, m));
      worst = std::max(worst, (y.at(k, m) - fine.truth.at(fine_t, m)).norm());
    }
  }
  EXPECT_LT(worst, 0.0005);
}

TEST(Resample, RejectsBadRates) {
  const Capture c = make_capture(1.0);
  EXPECT_THROW(resample_markers(c.truth, 0.0), std::invalid_argument);
  io::MarkerTrajectories x = c.truth;
  x.rate_hz = -1.0;
  EXPECT_THROW(resample_markers(x, 30.0), std::invalid_argument);
}

// ----------------------------------------------------------------------------------------------
// The pipeline

TEST(CleanMarkers, ReportCountsWhatWasInjected) {
  const Capture c = make_capture();
  io::MarkerTrajectories x = c.noisy;
  exchange(&x, 1, 5, 400, 639);
  exchange(&x, 8, 9, 1500, 1619);
  displace(&x, c.segment, 3, 1000, 1010, 0.1);  // a ghost
  clear(&x, 0, 600, 604);
  clear(&x, 2, 800, 829);
  clear(&x, 6, 1200, 1259);
  clear(&x, 10, 1700, 1749);  // segment 2: 2 neighbours, left
  const double raw_error = rms_error_all(c.noisy, c.truth);

  const CleanReport r = clean_markers(&x, c.segment);
  ASSERT_EQ(r.markers.size(), 12u);
  const MarkerCleanEntry& m3 = r.markers[3];
  EXPECT_EQ(m3.label, "S0M3");
  EXPECT_EQ(m3.ghost_runs, 1);
  EXPECT_EQ(m3.frames_cleared, 11);
  EXPECT_EQ(m3.gaps_found, 1) << "the cleared ghost is a gap";
  EXPECT_EQ(m3.gaps_spline, 1);
  EXPECT_EQ(r.markers[0].samples_missing_before, 5);
  EXPECT_EQ(r.markers[0].gaps_spline, 1);
  EXPECT_EQ(r.markers[2].gaps_rigid, 1);
  EXPECT_EQ(r.markers[6].frames_rigid, 60);
  EXPECT_EQ(r.markers[10].gaps_left, 1);
  EXPECT_EQ(r.markers[10].frames_left, 50);
  EXPECT_EQ(r.markers[10].samples_missing_after, 50);
  EXPECT_EQ(r.markers[1].swap_events, 1);
  EXPECT_EQ(r.markers[5].frames_swapped, 240);
  EXPECT_EQ(r.markers[9].frames_swapped, 120);
  EXPECT_EQ(r.totals.swap_events, 4);
  EXPECT_EQ(r.totals.frames_swapped, 2 * 240 + 2 * 120);
  EXPECT_EQ(r.totals.samples_missing_before, 5 + 30 + 60 + 50);
  EXPECT_EQ(r.totals.samples_missing_after, 50);
  EXPECT_EQ(r.totals.gaps_found, 5);
  EXPECT_EQ(r.totals.gaps_spline, 2);
  EXPECT_EQ(r.totals.gaps_rigid, 2);
  EXPECT_EQ(r.totals.gaps_left, 1);
  EXPECT_EQ(r.totals.ghost_runs, 1);
  ASSERT_EQ(r.swaps.size(), 2u);
  ASSERT_EQ(r.gaps_left.size(), 1u);
  EXPECT_EQ(r.gaps_left[0].marker, 10);
  EXPECT_DOUBLE_EQ(r.cutoff_hz, 10.0);

  const double cleaned_error = rms_error_all(x, c.truth);
  std::printf(
      "pipeline: RMS error %.2f mm raw (noise only) -> %.2f mm cleaned; jitter %.2f -> %.2f mm\n",
      1e3 * raw_error, 1e3 * cleaned_error, r.totals.jitter_before_mm, r.totals.jitter_after_mm);
  EXPECT_LT(cleaned_error, 0.6 * raw_error);
  EXPECT_GT(r.totals.jitter_before_mm, 2.5);
  EXPECT_LT(r.totals.jitter_after_mm, 0.5 * r.totals.jitter_before_mm);
  for (const MarkerCleanEntry& e : r.markers)
    EXPECT_LT(e.jitter_after_mm, e.jitter_before_mm) << e.label;

  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["markers"].size(), 12u);
  EXPECT_EQ(j["markers"][3]["frames_cleared"], 11);
  EXPECT_EQ(j["totals"]["gaps_left"], 1);
  EXPECT_EQ(j["swaps"][0]["a"], "S0M1");
  EXPECT_EQ(j["swaps"][0]["b"], "S1M1");
  EXPECT_EQ(j["swaps"][0]["first_frame"], 400);
  EXPECT_EQ(j["gaps_left"][0]["reason"], "too_few_neighbours");
  EXPECT_EQ(j["options"]["gaps"]["rigid_max_gap_s"], 0.5);
  EXPECT_TRUE(j["markers"][0]["jitter_after_mm"].is_number());
}

TEST(CleanMarkers, ResidualJitterMeasuresWhatLiesAbove6Hz) {
  const Capture c = make_capture();
  const double noisy = residual_jitter_mm(c.noisy, 0);
  const double smooth = residual_jitter_mm(c.truth, 0);
  std::printf(
      "residual jitter: %.2f mm for 2 mm white noise per axis, %.4f mm for the smooth truth\n",
      noisy, smooth);
  EXPECT_GT(noisy, 3.0);
  EXPECT_LT(noisy, 3.6);
  EXPECT_LT(smooth, 0.05);
  EXPECT_THROW(residual_jitter_mm(c.noisy, 12), std::invalid_argument);
  EXPECT_THROW(residual_jitter_mm(c.noisy, 0, 0.0), std::invalid_argument);
}

TEST(CleanMarkers, StepsCanBeTurnedOffAndNaNJitterIsNull) {
  Capture c = make_capture(2.0);
  clear(&c.noisy, 11, 0, c.noisy.num_frames() - 1);  // never seen
  io::MarkerTrajectories x = c.noisy;
  CleanOptions o;
  o.swaps.enabled = false;
  o.gaps.enabled = false;
  o.lowpass.enabled = false;
  const CleanReport r = clean_markers(&x, c.segment, o);
  EXPECT_TRUE(all_equal(x, c.noisy));
  EXPECT_EQ(r.markers[11].gaps_left, 1);
  EXPECT_EQ(r.markers[11].frames_left, c.noisy.num_frames());
  EXPECT_TRUE(std::isnan(r.markers[11].jitter_before_mm));
  EXPECT_TRUE(r.to_json()["markers"][11]["jitter_before_mm"].is_null());
  EXPECT_EQ(r.cutoff_hz, 0.0);
}

TEST(CleanMarkers, RejectsBadInputWithClearMessages) {
  Capture c = make_capture(1.0);
  auto message = [&](auto&& call) -> std::string {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no exception)";
  };
  const std::vector<int> wrong(3, 0);
  EXPECT_NE(
      message([&] { clean_markers(&c.noisy, wrong); }).find("segment has 3 entries for 12 markers"),
      std::string::npos);
  io::MarkerTrajectories slow = c.noisy;
  slow.rate_hz = 0.0;
  EXPECT_NE(message([&] { clean_markers(&slow, c.segment); }).find("rate_hz"), std::string::npos);
  CleanOptions o;
  o.lowpass.cutoff_hz = 60.0;
  const std::string m = message([&] { clean_markers(&c.noisy, c.segment, o); });
  EXPECT_NE(m.find("Nyquist"), std::string::npos) << m;
  EXPECT_TRUE(all_equal(c.noisy, make_capture(1.0).noisy)) << "nothing changed before the throw";
  io::MarkerTrajectories half_gap = c.noisy;
  half_gap.positions(7, 3 * 2 + 1) = std::nan("");
  EXPECT_NE(message([&] { clean_markers(&half_gap, c.segment); }).find("S0M2) at row 7"),
            std::string::npos);
  half_gap.positions(7, 3 * 2 + 1) = std::numeric_limits<double>::infinity();
  EXPECT_NE(message([&] { clean_markers(&half_gap, c.segment); }).find("three finite numbers"),
            std::string::npos);
}

// ----------------------------------------------------------------------------------------------
// Real data: the Vicon file's markers, cleaned without a segment map (splines and low-pass only).

void clean_real_file_without_segments(const std::filesystem::path& path) {
  io::MarkerTrajectories x = io::read_c3d(path, {false}).points;
  const io::MarkerTrajectories raw = x;
  const std::vector<int> unknown(static_cast<size_t>(x.num_markers()), -1);
  const CleanReport r = clean_markers(&x, unknown);
  std::printf(
      "%s: %d markers, %d frames at %.0f Hz; missing %d -> %d samples, %d gaps (%d spline, "
      "%d left); jitter %.2f -> %.2f mm\n",
      path.filename().c_str(), x.num_markers(), x.num_frames(), x.rate_hz,
      r.totals.samples_missing_before, r.totals.samples_missing_after, r.totals.gaps_found,
      r.totals.gaps_spline, r.totals.gaps_left, r.totals.jitter_before_mm,
      r.totals.jitter_after_mm);
  EXPECT_EQ(r.totals.swap_events, 0) << "nothing to check without segments";
  EXPECT_EQ(r.totals.gaps_found, static_cast<int>(find_gaps(raw).size()));
  EXPECT_EQ(r.totals.gaps_found, r.totals.gaps_spline + r.totals.gaps_left);
  EXPECT_EQ(r.totals.samples_missing_after,
            r.totals.samples_missing_before - r.totals.frames_spline);
  EXPECT_LE(r.totals.jitter_after_mm, r.totals.jitter_before_mm);
  for (int t = 0; t < x.num_frames(); ++t) {
    for (int m = 0; m < x.num_markers(); ++m) {
      if (!raw.valid(t, m)) continue;
      ASSERT_TRUE(x.valid(t, m));
      ASSERT_LT((x.at(t, m) - raw.at(t, m)).norm(), 0.05) << "cleaning moved a sample far";
    }
  }
}

TEST(CleanMarkers, RealViconFilesWithoutSegments) {
  SH_REQUIRE_SHARED(vicon, "mocap/markers_analogs.c3d");
  SH_REQUIRE_SHARED(walking, "mocap/walking2.c3d");
  clean_real_file_without_segments(vicon);
  clean_real_file_without_segments(walking);
}

TEST(CleanMarkers, RealViconBoxIsRigid) {
  SH_REQUIRE_SHARED(path, "mocap/markers_analogs.c3d");
  const io::MarkerTrajectories raw = io::read_c3d(path, {false}).points;
  // The first eight markers ("boite:...") sit on a rigid box; the subject's are left unknown.
  std::vector<int> segment(static_cast<size_t>(raw.num_markers()), -1);
  for (int m = 0; m < 8; ++m) {
    ASSERT_EQ(raw.labels[m].rfind("boite:", 0), 0u) << raw.labels[m];
    segment[m] = 0;
  }
  const Eigen::MatrixXd d = reference_distances(raw, segment);
  io::MarkerTrajectories as_is = raw;
  const SwapReport none = repair_swaps(&as_is, segment);
  std::printf(
      "box: %d x %d reference distances, e.g. %s-%s %.1f mm; %zu swaps, %zu ghosts in the file\n",
      8, 8, raw.labels[4].c_str(), raw.labels[5].c_str(), 1e3 * d(4, 5), none.swaps.size(),
      none.ghosts.size());
  EXPECT_TRUE(none.swaps.empty());
  EXPECT_TRUE(none.ghosts.empty());

  io::MarkerTrajectories x = raw;
  exchange(&x, 4, 5, 200, 299);
  clear(&x, 6, 300, 349);  // 50 frames = 0.5 s at 100 Hz
  const SwapReport r = repair_swaps(&x, segment);
  ASSERT_EQ(r.swaps.size(), 1u);
  EXPECT_EQ(r.swaps[0].marker_a, 4);
  EXPECT_EQ(r.swaps[0].marker_b, 5);
  EXPECT_EQ(r.swaps[0].first_frame, 200);
  EXPECT_EQ(r.swaps[0].last_frame, 299);
  const GapReport g = fill_gaps(&x, segment);
  EXPECT_EQ(g.gaps_rigid[6], 1);
  const double error = rms_error(x, raw, 6, 300, 349);
  std::printf("box: rigid fill of 50 frames %.2f mm RMS from the recorded positions\n",
              1e3 * error);
  EXPECT_LT(error, 0.002);
}

}  // namespace
}  // namespace sh::mocap
