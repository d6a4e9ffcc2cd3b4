#include "sh/motion/parts.h"

#include <random>
#include <set>
#include <stdexcept>

#include <gtest/gtest.h>

#include "sh/motion/frame333.h"
#include "sh/motion/skeleton.h"

namespace sh::motion {
namespace {

RowMatrixXd random_frames(int T, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RowMatrixXd f(T, kFrameDims);
  for (int t = 0; t < T; ++t) {
    for (int c = 0; c < kFrameDims; ++c) f(t, c) = u(rng);
  }
  return f;
}

TEST(MotionParts, DimsAndLeftoverColumns) {
  EXPECT_EQ(part_dims(Part::kUpper), 78);
  EXPECT_EQ(part_dims(Part::kHands), 180);
  EXPECT_EQ(part_dims(Part::kLower), 57);
  EXPECT_EQ(part_dims(Part::kUpper) + part_dims(Part::kHands) + part_dims(Part::kLower), 315);
  std::set<int> used;
  for (Part p : kParts) {
    for (int c : part_columns(p)) {
      EXPECT_GE(c, 0);
      EXPECT_LT(c, kFrameDims);
      EXPECT_TRUE(used.insert(c).second) << "column " << c << " in two parts";
    }
  }
  EXPECT_EQ(used.size(), 315u);
  // The 18 leftover columns are exactly jaw and both eyes (joints 22..24 -> 132..149).
  std::set<int> leftover;
  for (int c = 0; c < kFrameDims; ++c) {
    if (!used.count(c)) leftover.insert(c);
  }
  ASSERT_EQ(leftover.size(), 18u);
  EXPECT_EQ(*leftover.begin(), 6 * joint_index("jaw"));
  EXPECT_EQ(*leftover.rbegin(), 6 * joint_index("right_eye_smplhf") + 5);
}

TEST(MotionParts, JointLists) {
  const std::vector<int> upper = {3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21};
  const std::vector<int> lower = {0, 1, 2, 4, 5, 7, 8, 10, 11};
  EXPECT_EQ(part_joints(Part::kUpper), upper);
  EXPECT_EQ(part_joints(Part::kLower), lower);
  ASSERT_EQ(part_joints(Part::kHands).size(), 30u);
  EXPECT_EQ(part_joints(Part::kHands).front(), 25);
  EXPECT_EQ(part_joints(Part::kHands).back(), 54);
  // Columns follow the joints, 6 each, and lower ends with the root translation.
  const std::vector<int>& uc = part_columns(Part::kUpper);
  EXPECT_EQ(uc[0], 18);
  EXPECT_EQ(uc[6], 36);
  EXPECT_EQ(uc.back(), 6 * 21 + 5);
  const std::vector<int>& lc = part_columns(Part::kLower);
  EXPECT_EQ(lc[0], 0);
  EXPECT_EQ(lc[53], 6 * 11 + 5);
  EXPECT_EQ(lc[54], kTransCol);
  EXPECT_EQ(lc[56], kTransCol + 2);
  EXPECT_EQ(part_columns(Part::kHands).front(), 150);
  EXPECT_EQ(part_columns(Part::kHands).back(), 329);
}

TEST(MotionParts, Names) {
  for (Part p : kParts) EXPECT_EQ(part_from_name(part_name(p)), p);
  EXPECT_EQ(part_name(Part::kHands), "hands");
  EXPECT_THROW(part_from_name("hand"), std::invalid_argument);
  EXPECT_THROW(part_from_name("Upper"), std::invalid_argument);
}

TEST(MotionParts, SplitMergeRoundTrip) {
  const RowMatrixXd f = random_frames(20, 3);
  const RowMatrixXd up = split_part(f, Part::kUpper);
  const RowMatrixXd ha = split_part(f, Part::kHands);
  const RowMatrixXd lo = split_part(f, Part::kLower);
  ASSERT_EQ(up.cols(), 78);
  ASSERT_EQ(ha.cols(), 180);
  ASSERT_EQ(lo.cols(), 57);
  EXPECT_EQ(RowMatrixXd(up.leftCols(6)), RowMatrixXd(f.middleCols(18, 6)));
  EXPECT_EQ(RowMatrixXd(lo.rightCols(3)), RowMatrixXd(f.rightCols(3)));
  EXPECT_EQ(merge_parts(up, ha, lo, &f), f);

  // Without a base, the 18 leftover columns are identity 6D and the rest match.
  const RowMatrixXd m = merge_parts(up, ha, lo);
  for (Part p : kParts) {
    for (int c : part_columns(p)) EXPECT_EQ(RowMatrixXd(m.col(c)), RowMatrixXd(f.col(c)));
  }
  for (int j = 22; j <= 24; ++j) {
    const double id[6] = {1, 0, 0, 0, 1, 0};
    for (int k = 0; k < 6; ++k) {
      EXPECT_TRUE((m.col(6 * j + k).array() == id[k]).all()) << "joint " << j << " dim " << k;
    }
  }
  // With another base, only the leftover columns come from it.
  const RowMatrixXd other = random_frames(20, 4);
  const RowMatrixXd mb = merge_parts(up, ha, lo, &other);
  EXPECT_EQ(RowMatrixXd(mb.middleCols(132, 18)), RowMatrixXd(other.middleCols(132, 18)));
  EXPECT_EQ(RowMatrixXd(mb.leftCols(132)), RowMatrixXd(f.leftCols(132)));
  EXPECT_EQ(RowMatrixXd(mb.rightCols(183)), RowMatrixXd(f.rightCols(183)));
}

TEST(MotionParts, RejectsBadShapes) {
  const RowMatrixXd f = random_frames(4, 5);
  EXPECT_THROW(split_part(RowMatrixXd(4, 330), Part::kUpper), std::invalid_argument);
  const RowMatrixXd up = split_part(f, Part::kUpper), ha = split_part(f, Part::kHands),
                    lo = split_part(f, Part::kLower);
  EXPECT_THROW(merge_parts(ha, up, lo), std::invalid_argument);
  EXPECT_THROW(merge_parts(up, ha, RowMatrixXd(4, 54)), std::invalid_argument);
  EXPECT_THROW(merge_parts(up, ha, RowMatrixXd(3, 57)), std::invalid_argument);
  const RowMatrixXd short_base = random_frames(3, 6);
  EXPECT_THROW(merge_parts(up, ha, lo, &short_base), std::invalid_argument);
}

}  // namespace
}  // namespace sh::motion
