// The built-in G1: the generated rows of g1_table.cpp assembled into a RobotModel, and the
// joint-order maps between hardware and IsaacLab order.
#include "sh/robot/g1.h"

#include <stdexcept>
#include <string>

#include "g1_table.h"

namespace sh::robot {
namespace {

Eigen::Vector3d vec3(const double (&v)[3]) { return Eigen::Vector3d(v[0], v[1], v[2]); }
Quat quat4(const double (&q)[4]) { return Quat(q[0], q[1], q[2], q[3]).normalized(); }

RobotModel build_g1() {
  namespace t = g1_table;
  RobotModel m;
  m.name = "g1";
  m.source = "built-in";
  m.base_pos0 = vec3(t::kBasePos0);
  m.base_quat0 = quat4(t::kBaseQuat0);
  m.bodies.resize(t::kNumBodies);
  for (int i = 0; i < t::kNumBodies; ++i) {
    const t::BodyRow& r = t::kBodies[i];
    Body& b = m.bodies[i];
    b.name = r.name;
    b.parent = r.parent;
    b.pos = vec3(r.pos);
    b.quat = quat4(r.quat);
    b.mass = r.mass;
    b.com = vec3(r.com);
    const double* I = r.inertia;  // xx yy zz xy xz yz
    b.inertia << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  }
  m.joints.resize(t::kNumJoints);
  for (int j = 0; j < t::kNumJoints; ++j) {
    const t::JointRow& r = t::kJoints[j];
    Joint& jt = m.joints[j];
    jt.name = r.name;
    jt.body = r.body;
    jt.axis = vec3(r.axis).normalized();
    jt.lower = r.lower;
    jt.upper = r.upper;
    jt.velocity_limit = r.velocity;
    jt.effort_limit = r.effort;
    jt.armature = r.armature;
    m.bodies[r.body].joint = j;
  }
  for (int g = 0; g < t::kNumGeoms; ++g) {
    const t::GeomRow& r = t::kGeoms[g];
    Geom geom;
    geom.type = r.type;
    geom.pos = vec3(r.pos);
    geom.quat = quat4(r.quat);
    geom.size = vec3(r.size);
    m.bodies[r.body].geoms.push_back(geom);
  }
  for (int v = 0; v < t::kNumVisuals; ++v) {
    const t::VisualRow& r = t::kVisuals[v];
    Visual vis;
    vis.mesh = r.mesh;
    vis.file = r.file;
    vis.pos = vec3(r.pos);
    vis.quat = quat4(r.quat);
    m.bodies[r.body].visuals.push_back(vis);
  }
  for (int s = 0; s < t::kNumSites; ++s) {
    const t::SiteRow& r = t::kSites[s];
    Site site;
    site.name = r.name;
    site.body = r.body;
    site.pos = vec3(r.pos);
    site.quat = quat4(r.quat);
    m.sites.push_back(site);
  }
  m.isaaclab_index.assign(kG1HardwareToIsaacLab.begin(), kG1HardwareToIsaacLab.end());
  return m;
}

void require_map(const RobotModel& model, const Eigen::VectorXd& q, const char* what) {
  if (model.isaaclab_index.empty()) {
    throw std::invalid_argument(std::string(what) + ": model '" + model.name +
                                "' has no IsaacLab joint map");
  }
  if (q.size() != static_cast<Eigen::Index>(model.isaaclab_index.size())) {
    throw std::invalid_argument(std::string(what) + ": expected " +
                                std::to_string(model.isaaclab_index.size()) +
                                " joint values, got " + std::to_string(q.size()));
  }
}

// SONIC's default standing pose by joint name (hardware order; g1.h).
struct DefaultAngle {
  const char* joint;
  double q;
};
constexpr DefaultAngle kDefaultPose[kG1NumJoints] = {
    {"left_hip_pitch_joint", -0.312},     {"left_hip_roll_joint", 0.0},
    {"left_hip_yaw_joint", 0.0},          {"left_knee_joint", 0.669},
    {"left_ankle_pitch_joint", -0.363},   {"left_ankle_roll_joint", 0.0},
    {"right_hip_pitch_joint", -0.312},    {"right_hip_roll_joint", 0.0},
    {"right_hip_yaw_joint", 0.0},         {"right_knee_joint", 0.669},
    {"right_ankle_pitch_joint", -0.363},  {"right_ankle_roll_joint", 0.0},
    {"waist_yaw_joint", 0.0},             {"waist_roll_joint", 0.0},
    {"waist_pitch_joint", 0.0},
    {"left_shoulder_pitch_joint", 0.2},   {"left_shoulder_roll_joint", 0.2},
    {"left_shoulder_yaw_joint", 0.0},     {"left_elbow_joint", 0.6},
    {"left_wrist_roll_joint", 0.0},       {"left_wrist_pitch_joint", 0.0},
    {"left_wrist_yaw_joint", 0.0},
    {"right_shoulder_pitch_joint", 0.2},  {"right_shoulder_roll_joint", -0.2},
    {"right_shoulder_yaw_joint", 0.0},    {"right_elbow_joint", 0.6},
    {"right_wrist_roll_joint", 0.0},      {"right_wrist_pitch_joint", 0.0},
    {"right_wrist_yaw_joint", 0.0},
};

}  // namespace

const std::array<const char*, 2> kG1FootBodies = {"left_ankle_roll_link", "right_ankle_roll_link"};
const std::array<Eigen::Vector3d, kG1FootContactsPerFoot> kG1FootContacts = {
    Eigen::Vector3d(-0.05, 0.025, -0.035), Eigen::Vector3d(-0.05, -0.025, -0.035),
    Eigen::Vector3d(0.12, 0.03, -0.035), Eigen::Vector3d(0.12, -0.03, -0.035)};
const Eigen::Vector3d kG1SoleCentre(0.035, 0.0, -0.035);

Eigen::VectorXd g1_default_pose(const RobotModel& model) {
  Eigen::VectorXd q(model.nq());
  for (int j = 0; j < model.nq(); ++j) {
    const std::string& name = model.joints[j].name;
    const DefaultAngle* found = nullptr;
    for (const DefaultAngle& d : kDefaultPose) {
      if (name == d.joint) found = &d;
    }
    if (!found) throw std::invalid_argument("joint '" + name + "' is not a G1 joint");
    q[j] = found->q;
  }
  return q;
}

const RobotModel& g1_model() {
  static const RobotModel model = build_g1();  // C++11 static init is thread-safe
  return model;
}

Eigen::VectorXd to_isaaclab(const RobotModel& model, const Eigen::VectorXd& q_hardware) {
  require_map(model, q_hardware, "to_isaaclab");
  Eigen::VectorXd out(q_hardware.size());
  for (Eigen::Index h = 0; h < q_hardware.size(); ++h) out[model.isaaclab_index[h]] = q_hardware[h];
  return out;
}

Eigen::VectorXd from_isaaclab(const RobotModel& model, const Eigen::VectorXd& q_isaaclab) {
  require_map(model, q_isaaclab, "from_isaaclab");
  Eigen::VectorXd out(q_isaaclab.size());
  for (Eigen::Index h = 0; h < q_isaaclab.size(); ++h) out[h] = q_isaaclab[model.isaaclab_index[h]];
  return out;
}

}  // namespace sh::robot
