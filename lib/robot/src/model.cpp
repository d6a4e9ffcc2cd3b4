// Index lookups and limit vectors of a RobotModel. Models are small (tens of bodies), so a
// linear scan by name is as fast as a map and keeps the struct plain.
#include "sh/robot/model.h"

namespace sh::robot {
namespace {

template <typename T>
int find_by_name(const std::vector<T>& items, const std::string& name) {
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

template <typename F>
Eigen::VectorXd per_joint(const std::vector<Joint>& joints, F&& value) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(joints.size()));
  for (size_t j = 0; j < joints.size(); ++j) v[static_cast<Eigen::Index>(j)] = value(joints[j]);
  return v;
}

}  // namespace

int RobotModel::body_index(const std::string& n) const { return find_by_name(bodies, n); }
int RobotModel::joint_index(const std::string& n) const { return find_by_name(joints, n); }
int RobotModel::site_index(const std::string& n) const { return find_by_name(sites, n); }

Eigen::VectorXd RobotModel::lower_limits() const {
  return per_joint(joints, [](const Joint& j) { return j.lower; });
}
Eigen::VectorXd RobotModel::upper_limits() const {
  return per_joint(joints, [](const Joint& j) { return j.upper; });
}
Eigen::VectorXd RobotModel::velocity_limits() const {
  return per_joint(joints, [](const Joint& j) { return j.velocity_limit; });
}
Eigen::VectorXd RobotModel::effort_limits() const {
  return per_joint(joints, [](const Joint& j) { return j.effort_limit; });
}

double RobotModel::total_mass() const {
  double m = 0.0;
  for (const Body& b : bodies) m += b.mass;
  return m;
}

}  // namespace sh::robot
