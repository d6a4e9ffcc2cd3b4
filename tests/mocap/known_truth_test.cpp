// The known-truth recovery: markers synthesised from the real BEAT2 clip through the
// stand-in body and the Motive Baseline layout at 120 Hz, with 2 mm noise, 5 % of samples
// dropped in gaps of up to 0.5 s and two label swaps; cleaned, resampled to 30 fps, fitted.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "mocap_test_util.h"
#include "sh/mocap/clean.h"
#include "sh/mocap/filter.h"

namespace sh::mocap {
namespace {

TEST(KnownTruth, SwapsFoundAndJointsRecoveredFromNoisyGappyMarkers) {
  SH_REQUIRE_SHARED(clip_path, "beat2-sample/2_scott_0_1_1.npz");
  const int first = 300, count = 600;  // 20 s of the clip
  const test::KnownTruth truth = test::make_truth(clip_path, first, count, 120.0, "motive-baseline");
  io::MarkerTrajectories m = truth.markers;
  const int T = m.num_frames(), M = m.num_markers();

  std::mt19937 rng(16);
  std::normal_distribution<double> noise(0.0, 0.002);
  for (Eigen::Index i = 0; i < m.positions.size(); ++i) m.positions.data()[i] += noise(rng);

  // Two swaps between markers of different segments.
  const int lthigh = m.find("LThigh"), rthigh = m.find("RThigh"), rshin = m.find("RShin"), rknee = m.find("RKneeOut");
  ASSERT_GE(std::min({lthigh, rthigh, rshin, rknee}), 0);
  const auto swap = [&](int a, int b, int t0, int t1) {
    for (int t = t0; t <= t1; ++t) {
      const Eigen::Vector3d pa = m.at(t, a);
      m.set(t, a, m.at(t, b));
      m.set(t, b, pa);
    }
  };
  swap(lthigh, rthigh, 1000, 1089);
  swap(rshin, rknee, 1500, 1559);

  // 5 % of samples in gaps of 3 to 60 frames (0.5 s), away from the swaps' markers.
  std::uniform_int_distribution<int> length(3, 60), marker(0, M - 1), start(0, T - 61);
  long dropped = 0;
  while (dropped < static_cast<long>(0.05 * T * M)) {
    const int k = marker(rng);
    if (k == lthigh || k == rthigh || k == rshin || k == rknee) continue;
    const int t0 = start(rng), n = length(rng);
    for (int t = t0; t < t0 + n; ++t) {
      if (m.valid(t, k)) m.clear(t, k), ++dropped;
    }
  }

  const CleanReport report = clean_markers(&m, truth.segment);
  // Both swaps found, over the frames injected.
  EXPECT_EQ(report.swaps.size(), 2u) << report.to_json()["swaps"].dump() << report.to_json()["ghosts"].dump();
  ASSERT_GE(report.swaps.size(), 2u);
  // Each injected swap is one event between the markers injected, over the frames injected.
  const auto found = [&](int a, int b, int t0, int t1) {
    for (const SwapEvent& s : report.swaps) {
      if (std::minmax(a, b) == std::minmax(s.marker_a, s.marker_b) && std::abs(s.first_frame - t0) <= 2 &&
          std::abs(s.last_frame - t1) <= 2) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(found(lthigh, rthigh, 1000, 1089));
  EXPECT_TRUE(found(rshin, rknee, 1500, 1559));

  const io::MarkerTrajectories at30 = resample_markers(m, 30.0);
  FitOptions options;
  options.threads = 2;
  const SubjectFit subject = fit_subject(body::standin_body(), builtin_layout("motive-baseline"), at30, options);
  const FrameFits fits = fit_frames(body::standin_body(), subject, at30, options);
  const test::JointError e = test::joint_error(truth, subject.betas, fits, 4);
  std::printf("known truth: %ld samples dropped (%.1f %%), %d gaps filled, %d left; marker RMS %.2f mm; joints 0-21 "
              "mean %.2f mm, worst %.2f mm (joint %d); %.0f frames/s with 2 threads\n",
              dropped, 100.0 * dropped / (double(T) * M), report.totals.gaps_spline + report.totals.gaps_rigid,
              report.totals.gaps_left, 1e3 * fits.rms_m, 1e3 * e.mean_m, 1e3 * e.max_m, e.worst_joint,
              fits.poses.rows() / fits.seconds);
  if (std::getenv("SH_DEBUG_FIT")) {
    int seen = 0;
    for (int k = 0; k < at30.num_markers(); ++k) seen += at30.valid(e.worst_frame, k) ? 1 : 0;
    std::printf("betas %.3f (truth %.3f); worst frame %d sees %d of %d markers; ", subject.betas(0), truth.betas(0),
                e.worst_frame, seen, at30.num_markers());
    for (int k = 0; k < at30.num_markers(); ++k) {
      if (!at30.valid(e.worst_frame, k)) std::printf("%s ", at30.labels[static_cast<size_t>(k)].c_str());
    }
    std::printf("\n");
  }
  EXPECT_LT(e.mean_m, 0.010);
  EXPECT_LT(e.max_m, 0.025);
  EXPECT_LT(fits.rms_m, 0.005);
}

}  // namespace
}  // namespace sh::mocap
