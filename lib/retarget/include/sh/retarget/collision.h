// Self-collision of a robot pose: which links interpenetrate (a hand inside the torso, a knee
// inside the other thigh), found with Embree ray queries on the robot's collision geometry.
//
// Each body's capsules / boxes / spheres / cylinders are tessellated once into closed
// triangle meshes (one Embree scene per body, placed per pose by an instance transform). A
// sample point of link A (its mesh vertices, plus face grid points on boxes) is inside a geom
// of link B when rays from it cross that geom's surface an odd number of times; three rays in
// fixed directions vote, so a ray grazing an edge cannot decide alone. Only pairs whose world
// bounding boxes overlap are tested. Pairs never tested: bodies at most `exclude_within`
// joints apart in the tree (default 3: parent and child, and e.g. pelvis and torso across the
// two waist joints, whose fitted boxes meet where the real shells clear each other), and
// pairs that already overlap at the model's zero pose (built into each other).
#pragma once

#include <memory>
#include <utility>
#include <vector>

#include "sh/robot/kinematics.h"
#include "sh/robot/model.h"

namespace sh::retarget {

class SelfCollision {
 public:
  // segments: tessellation around the axis of round geoms.
  explicit SelfCollision(const robot::RobotModel& model, int exclude_within = 3, int segments = 12);
  ~SelfCollision();
  SelfCollision(const SelfCollision&) = delete;
  SelfCollision& operator=(const SelfCollision&) = delete;

  // After forward_kinematics(model, ..., data): the body pairs (a < b) in collision.
  std::vector<std::pair<int, int>> check(const robot::RobotData& data);
  // The pairs skipped (adjacent or built into each other), a < b.
  const std::vector<std::pair<int, int>>& excluded() const;
  int num_triangles() const;
  int num_bodies() const;  // bodies with collision geometry (0: nothing can be checked)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::retarget
