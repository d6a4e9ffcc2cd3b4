// The stand-in's numbers: 55 rest joints and a few surface "tips", derived from the CC0
// MakeHuman rigs by scripts/derive_standin.py (the table itself is standin_skeleton.cpp).
#pragma once

#include <array>
#include <string_view>

#include "sh/motion/skeleton.h"

namespace sh::body::standin {

using Point = std::array<double, 3>;

struct NamedPoint {
  const char* name;
  Point p;
};

inline constexpr int kNumTips = 14;

// SMPL-X joint order, metres, SMPL-X model space, T-pose.
extern const std::array<Point, motion::kNumJoints> kRestJoints;
// head_top, chin, left/right_toe, left/right_{index,middle,pinky,ring,thumb}_tip.
extern const std::array<NamedPoint, kNumTips> kTips;

// The tip of that name; throws std::out_of_range if there is none.
Point tip(std::string_view name);

}  // namespace sh::body::standin
