// MarkerTrajectories: label lookup and frame subsets.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sh/io/markers.h"

namespace sh::io {
namespace {

MarkerTrajectories capture() {
  MarkerTrajectories m;
  m.labels = {"Anna:LWristOut", "RWristOut"};
  m.descriptions = {"left", ""};
  m.rate_hz = 120.0;
  m.first_frame = 7;
  m.source_units = "mm";
  m.up_axis = 'z';
  m.positions = motion::RowMatrixXd(5, 6);
  for (int t = 0; t < 5; ++t) {
    for (int c = 0; c < 6; ++c) m.positions(t, c) = 10 * t + c;
  }
  m.clear(2, 1);
  return m;
}

TEST(Markers, FindMatchesWithOrWithoutTheSubjectPrefix) {
  const MarkerTrajectories m = capture();
  EXPECT_EQ(m.find("LWristOut"), 0);
  EXPECT_EQ(m.find("Anna:LWristOut"), 0);
  EXPECT_EQ(m.find("RWristOut"), 1);
  EXPECT_EQ(m.find("WristOut"), -1);
}

TEST(Markers, FramesOfCopiesTheRowsAndAllTheMetadata) {
  const MarkerTrajectories m = capture();
  const MarkerTrajectories f = frames_of(m, 1, 3);
  EXPECT_EQ(f.labels, m.labels);
  EXPECT_EQ(f.descriptions, m.descriptions);
  EXPECT_EQ(f.rate_hz, 120.0);
  EXPECT_EQ(f.first_frame, 7);
  EXPECT_EQ(f.source_units, "mm");
  EXPECT_EQ(f.up_axis, 'z');
  ASSERT_EQ(f.num_frames(), 3);
  EXPECT_EQ(f.positions(0, 0), 10.0);
  EXPECT_EQ(f.positions(2, 5), 35.0);
  EXPECT_FALSE(f.valid(1, 1));  // frame 2's gap is frame 1 of the subset
  EXPECT_TRUE(f.valid(1, 0));
  const MarkerTrajectories empty = frames_of(m, 0, 0);
  EXPECT_EQ(empty.num_frames(), 0);
  EXPECT_EQ(empty.positions.cols(), 6);
  EXPECT_EQ(empty.labels, m.labels);
  EXPECT_THROW(frames_of(m, 3, 3), std::out_of_range);
  EXPECT_THROW(frames_of(m, -1, 1), std::out_of_range);
}

}  // namespace
}  // namespace sh::io
