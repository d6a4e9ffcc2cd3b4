// Body-part masks of the 333-d frame, as the part-wise RVQ-VAEs see them:
// upper = joints 3,6,9,12..21 (78 dims), hands = 25..54 (180), lower = 0,1,2,4,5,7,8,10,11
// plus the three root-translation columns (54 + 3 = 57). Jaw (22) and eyes (23, 24) belong to
// no part; merge() takes them from a base frame or sets them to the identity rotation.
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "sh/motion/types.h"

namespace sh::motion {

enum class Part { kUpper = 0, kHands = 1, kLower = 2 };
inline constexpr std::array<Part, 3> kParts = {Part::kUpper, Part::kHands, Part::kLower};

std::string_view part_name(Part part);           // "upper", "hands", "lower"
Part part_from_name(std::string_view name);      // throws std::invalid_argument
const std::vector<int>& part_joints(Part part);  // SMPL-X joint indices
const std::vector<int>& part_columns(Part part); // columns of the 333-d frame, in order
int part_dims(Part part);                        // 78, 180, 57

// frames: T x 333 -> T x part_dims(part).
RowMatrixXd split_part(const RowMatrixXd& frames, Part part);
// Inverse of split_part for all three parts. Columns of no part come from `base` (T x 333)
// if given, otherwise the identity 6D rotation (1 0 0 0 1 0).
RowMatrixXd merge_parts(const RowMatrixXd& upper, const RowMatrixXd& hands,
                        const RowMatrixXd& lower, const RowMatrixXd* base = nullptr);

}  // namespace sh::motion
