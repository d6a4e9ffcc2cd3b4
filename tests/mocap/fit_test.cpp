// Fitting recovers known poses: markers synthesised from the real BEAT2 clip through the
// stand-in body and a built-in layout, then fitted back.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mocap_test_util.h"
#include "sh/body/forward.h"
#include "sh/mocap/fit.h"
#include "sh/mocap/layout.h"
#include "sh/mocap/resume.h"

namespace sh::mocap {
namespace {

using motion::RowMatrixXd;

TEST(Layout, BuiltinsResolveOnTheStandinAndRoundTripThroughAFile) {
  for (const std::string& name : builtin_layout_names()) {
    const MarkerLayout l = builtin_layout(name);
    const ResolvedLayout r = resolve_layout(l, body::standin_body());
    ASSERT_EQ(r.size(), l.size()) << name;
    for (int m = 0; m < r.size(); ++m) {
      // A marker sits on the skin near its segment: within 45 cm of its joint (an ankle marker rides the knee).
      EXPECT_LT(r.offset[static_cast<size_t>(m)].norm(), 0.45) << name << " " << r.names[static_cast<size_t>(m)];
    }
  }
  EXPECT_EQ(builtin_layout("motive-baseline").size(), 39);
  EXPECT_EQ(builtin_layout("motive-baseline-fingers").size(), 49);
  EXPECT_EQ(builtin_layout("mosh").size(), 67);
  EXPECT_EQ(builtin_layout("opensim-gait").size(), 44);
  const auto dir = testing::temp_dir("layout");
  const MarkerLayout l = builtin_layout("motive-baseline");
  write_layout(dir / "suit.yaml", l);
  const MarkerLayout back = load_layout((dir / "suit.yaml").string());
  ASSERT_EQ(back.size(), l.size());
  for (int m = 0; m < l.size(); ++m) {
    EXPECT_EQ(back.markers[static_cast<size_t>(m)].name, l.markers[static_cast<size_t>(m)].name);
    EXPECT_EQ(back.markers[static_cast<size_t>(m)].joint, l.markers[static_cast<size_t>(m)].joint);
    EXPECT_EQ(back.markers[static_cast<size_t>(m)].at, l.markers[static_cast<size_t>(m)].at);
    EXPECT_LT((back.markers[static_cast<size_t>(m)].offset - l.markers[static_cast<size_t>(m)].offset).norm(), 1e-9);
  }
}

TEST(Layout, BadFilesNameTheFileAndTheMarker) {
  const auto dir = testing::temp_dir("layout-bad");
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  EXPECT_SH_ERROR(load_layout(write("a.yaml", "name: x\n")), "a.yaml", "markers");
  EXPECT_SH_ERROR(load_layout(write("b.yaml", "markers:\n  - {name: M1, joint: elbowz}\n")), "b.yaml", "M1",
                  "elbowz");
  EXPECT_SH_ERROR(load_layout(write("c.yaml", "markers:\n  - {name: M1, joint: head, offset: [1, 2]}\n")), "c.yaml",
                  "offset");
  EXPECT_SH_ERROR(load_layout(write("d.yaml", "markers:\n  - {name: M1, joint: head}\n  - {name: M1, joint: neck}\n")),
                  "d.yaml", "twice");
  EXPECT_SH_ERROR(load_layout((dir / "none.yaml").string()), "none.yaml", "built-in");
  // A vertex marker needs a mesh that has the vertex.
  MarkerLayout v;
  v.name = "vertex-layout";
  v.markers.push_back(MarkerSpec{"C7", -1, -1, Eigen::Vector3d::Zero(), 1000000});
  EXPECT_SH_ERROR(resolve_layout(v, body::standin_body()), "vertex-layout", "C7", "past");
}

TEST(Fit, RecoversKnownPosesFromCleanMarkers) {
  SH_REQUIRE_SHARED(clip_path, "beat2-sample/2_scott_0_1_1.npz");
  const test::KnownTruth truth = test::make_truth(clip_path, 300, 150, 30.0, "motive-baseline");
  FitOptions options;
  const SubjectFit subject = fit_subject(body::standin_body(), builtin_layout("motive-baseline"), truth.markers, options);
  const FrameFits fits = fit_frames(body::standin_body(), subject, truth.markers, options);
  const test::JointError e = test::joint_error(truth, subject.betas, fits);
  std::printf("clean markers: betas %.3f %.3f (truth %.3f %.3f), subject rms %.2f mm, markers rms %.2f mm, "
              "joints mean %.2f mm max %.2f mm (joint %d frame %d), %.0f frames/s\n",
              subject.betas(0), subject.betas(1), truth.betas(0), truth.betas(1), 1e3 * subject.rms_m,
              1e3 * fits.rms_m, 1e3 * e.mean_m, 1e3 * e.max_m, e.worst_joint, e.worst_frame, fits.poses.rows() / fits.seconds);
  EXPECT_LT(fits.rms_m, 0.002);
  EXPECT_LT(e.mean_m, 0.005);
  EXPECT_LT(e.max_m, 0.02);
  EXPECT_TRUE(fits.unfitted_frames.empty());
}

TEST(Fit, InterruptedFitsResumeFromTheirBlocks) {
  SH_REQUIRE_SHARED(clip_path, "beat2-sample/2_scott_0_1_1.npz");
  const test::KnownTruth truth = test::make_truth(clip_path, 300, 200, 30.0, "motive-baseline");
  const body::BodyModel& body = body::standin_body();
  FitOptions options;
  const auto dir = testing::temp_dir("resume") / "take";
  const SubjectFit subject = fit_subject_resumable(body, builtin_layout("motive-baseline"), truth.markers, options, dir);
  ASSERT_TRUE(std::filesystem::exists(dir / "subject.yaml"));
  ResumeStats first;
  const FrameFits full = fit_frames_resumable(body, subject, truth.markers, options, nullptr, dir, 60, {}, &first);
  EXPECT_EQ(first.blocks_fitted, 4);  // 200 frames in blocks of 60
  EXPECT_EQ(first.blocks_loaded, 0);
  const test::JointError e = test::joint_error(truth, subject.betas, full);
  EXPECT_LT(e.mean_m, 0.005);  // blocks meet without a seam worth the name
  EXPECT_LT(e.max_m, 0.02);

  // An interruption lost the third block: a rerun loads the subject and three blocks, fits one.
  std::filesystem::remove(dir / "frames_120.npz");
  const SubjectFit again = fit_subject_resumable(body, builtin_layout("motive-baseline"), truth.markers, options, dir);
  EXPECT_LT((again.betas - subject.betas).norm(), 1e-12);
  EXPECT_EQ(again.ignored_labels, subject.ignored_labels);
  ResumeStats second;
  const FrameFits resumed = fit_frames_resumable(body, again, truth.markers, options, nullptr, dir, 60, {}, &second);
  EXPECT_EQ(second.blocks_loaded, 3);
  EXPECT_EQ(second.blocks_fitted, 1);
  EXPECT_LT((resumed.poses - full.poses).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((resumed.trans - full.trans).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(resumed.rms_m, full.rms_m, 1e-9);

  // The folder of another capture (another frame count) is refused, naming the file.
  io::MarkerTrajectories shorter = truth.markers;
  shorter.positions.conservativeResize(150, Eigen::NoChange);
  EXPECT_SH_ERROR(fit_subject_resumable(body, builtin_layout("motive-baseline"), shorter, options, dir), "subject.json",
                  "200");
}

}  // namespace
}  // namespace sh::mocap
