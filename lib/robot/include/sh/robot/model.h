// Robot models: a kinematic tree with hinge joints on a floating base, limits, inertias, simple
// collision geometry and visual mesh names. Read-only after loading (one model serves many
// threads); per-call results live in RobotData (kinematics.h).
//
// Conventions as MuJoCo: Z up, X forward, Y left, metres, radians; quaternions (w, x, y, z).
// Each body's frame is placed in its parent's frame by (pos, quat) at zero joint angle; a body
// moved by a hinge turns about `axis` (in the body frame) through the point `anchor` (in the
// body frame; zero for the G1) by the joint angle. Body 0 is the floating base (root): its world
// pose is given to FK. Joints are stored in the robot's motor order (for the G1: hardware / DDS
// motor index order, which is also the MuJoCo qpos order of the official files).
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::robot {

using motion::Quat;  // (w, x, y, z)

// Collision primitives, in the body frame (as MuJoCo geoms).
enum class GeomType { kSphere, kCapsule, kCylinder, kBox };

struct Geom {
  GeomType type = GeomType::kSphere;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // centre in the body frame
  Quat quat = Quat(1, 0, 0, 0);                   // capsules and cylinders lie along local z
  // sphere: (radius, -, -); capsule and cylinder: (radius, half length of the axis segment, -);
  // box: half extents (x, y, z).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

// A visual mesh attached to a body (for rendering; kinematics never reads it).
struct Visual {
  std::string mesh;  // mesh name (MJCF asset name, or the URDF file stem), e.g. "pelvis"
  std::string file;  // resolved path for loaded files; the bare file name for the built-in model
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Quat quat = Quat(1, 0, 0, 0);
};

struct Body {
  std::string name;
  int parent = -1;  // index of the parent body; -1 for the root only
  int joint = -1;   // index of the hinge moving this body, -1 if welded to its parent (or root)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // origin in the parent frame at q = 0
  Quat quat = Quat(1, 0, 0, 0);                   // orientation in the parent frame at q = 0 (unit)
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          // centre of mass, body frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();      // about the CoM, body-frame axes
  std::vector<Geom> geoms;
  std::vector<Visual> visuals;
};

struct Joint {
  std::string name;
  int body = -1;                                   // the body it moves
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, body frame
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero(); // point on the axis, body frame
  double lower = -std::numeric_limits<double>::infinity();  // position limits [rad]
  double upper = std::numeric_limits<double>::infinity();
  double velocity_limit = std::numeric_limits<double>::infinity();  // [rad/s]; inf: unknown
  double effort_limit = std::numeric_limits<double>::infinity();    // [N m]; inf: unknown
  double armature = 0.0;  // reflected rotor inertia [kg m^2]
  double damping = 0.0;   // [N m s/rad]
  bool limited() const { return lower > -std::numeric_limits<double>::infinity() ||
                                upper < std::numeric_limits<double>::infinity(); }
};

// A named frame fixed to a body (MJCF site, IMU mount...).
struct Site {
  std::string name;
  int body = -1;
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Quat quat = Quat(1, 0, 0, 0);
};

struct RobotModel {
  std::string name;    // "g1" for the built-in, else the model name from the file
  std::string source;  // "built-in" or the file it was loaded from
  std::vector<Body> bodies;  // parents come before children; bodies[0] is the floating base
  std::vector<Joint> joints; // motor order (G1: hardware order, 29 joints)
  std::vector<Site> sites;
  // Where `Visual::file` of a built-in model is found (empty: the caller supplies a folder).
  std::filesystem::path mesh_dir;
  // isaaclab_index[j] = position of joint j in IsaacLab (policy) order; empty when the model
  // is not the G1 (or its joints do not all match the G1's names).
  std::vector<int> isaaclab_index;
  // Initial base pose (MJCF root body pos/quat; the G1 stands at z = 0.793).
  Eigen::Vector3d base_pos0 = Eigen::Vector3d::Zero();
  Quat base_quat0 = Quat(1, 0, 0, 0);

  int nq() const { return static_cast<int>(joints.size()); }  // joint angles
  int nv() const { return 6 + nq(); }  // velocity / Jacobian columns: base (6) then joints
  int nbody() const { return static_cast<int>(bodies.size()); }
  // Index by name, or -1 if absent.
  int body_index(const std::string& name) const;
  int joint_index(const std::string& name) const;
  int site_index(const std::string& name) const;
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  Eigen::VectorXd velocity_limits() const;
  Eigen::VectorXd effort_limits() const;
  double total_mass() const;
};

}  // namespace sh::robot
