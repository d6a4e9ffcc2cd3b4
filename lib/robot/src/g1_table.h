// The built-in G1 as plain rows of numbers (g1_table.cpp, written by scripts/derive_g1.py);
// g1.cpp turns them into a RobotModel.
#pragma once

#include "sh/robot/model.h"

namespace sh::robot::g1_table {

struct BodyRow {
  const char* name;
  int parent;
  double pos[3];
  double quat[4];
  double mass;
  double com[3];
  double inertia[6];  // about the com, body axes: xx yy zz xy xz yz
};
struct JointRow {
  const char* name;
  int body;
  double axis[3];
  double lower, upper, velocity, effort, armature;
};
struct GeomRow {
  int body;
  GeomType type;
  double pos[3];
  double quat[4];
  double size[3];
};
struct VisualRow {
  int body;
  const char* mesh;
  const char* file;
  double pos[3];
  double quat[4];
};
struct SiteRow {
  const char* name;
  int body;
  double pos[3];
  double quat[4];
};

extern const double kBasePos0[3];
extern const double kBaseQuat0[4];
extern const BodyRow kBodies[];
extern const int kNumBodies;
extern const JointRow kJoints[];
extern const int kNumJoints;
extern const GeomRow kGeoms[];
extern const int kNumGeoms;
extern const VisualRow kVisuals[];
extern const int kNumVisuals;
extern const SiteRow kSites[];
extern const int kNumSites;

}  // namespace sh::robot::g1_table
