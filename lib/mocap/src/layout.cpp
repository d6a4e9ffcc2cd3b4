// Marker layouts: the built-in tables, the file form, and resolution against a body.
//
// The built-in offsets were placed by hand on the stand-in's rest skeleton from the usual
// anatomical landmarks of each set (a ball marker on the skin over the landmark): they are
// starting points that fitting's stage one refines per subject, not measured surface points.
#include "sh/mocap/layout.h"

#include <algorithm>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "sh/body/forward.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/config.h"
#include "sh/motion/skeleton.h"

namespace sh::mocap {
namespace {

// One side of a symmetric set: the left marker; the right one mirrors x and swaps the joints.
struct Row {
  const char* name;   // without the side letter for paired rows (side prefix added)
  const char* joint;  // left-side joint name (or a midline joint)
  const char* at;     // nullptr: the joint itself
  double x, y, z;
};

std::string mirror_joint(const std::string& j) {
  if (j.rfind("left_", 0) == 0) return "right_" + j.substr(5);
  return j;
}

int joint_or_throw(const std::string& name) {
  const int j = motion::joint_index(name);
  if (j < 0) throw std::logic_error("built-in layout names an unknown joint: " + name);
  return j;
}

MarkerSpec spec(const std::string& name, const std::string& joint, const char* at, double x, double y,
                double z) {
  MarkerSpec s;
  s.name = name;
  s.joint = joint_or_throw(joint);
  s.at = at ? joint_or_throw(at) : -1;
  s.offset = Eigen::Vector3d(x, y, z);
  return s;
}

// Midline rows as they are; paired rows once with prefix `left`, mirrored with prefix `right`.
void add_rows(MarkerLayout* layout, const std::vector<Row>& midline, const std::vector<Row>& paired,
              const std::string& left, const std::string& right, bool side_is_prefix = true) {
  for (const Row& r : midline) layout->markers.push_back(spec(r.name, r.joint, r.at, r.x, r.y, r.z));
  for (const char* side : {"L", "R"}) {
    const bool is_left = side[0] == 'L';
    for (const Row& r : paired) {
      const std::string name = (is_left ? left : right) + r.name;
      const std::string joint = is_left ? std::string(r.joint) : mirror_joint(r.joint);
      const std::string at = r.at ? (is_left ? std::string(r.at) : mirror_joint(r.at)) : std::string();
      MarkerSpec s = spec(name, joint, nullptr, is_left ? r.x : -r.x, r.y, r.z);
      if (r.at) s.at = joint_or_throw(at);
      layout->markers.push_back(s);
    }
  }
  (void)side_is_prefix;
}

// Motive's Baseline labels (head 3, torso 4, waist 4, 7 per arm, 7 per leg with the toes).
MarkerLayout motive_baseline(bool fingers) {
  MarkerLayout l;
  l.name = fingers ? "motive-baseline-fingers" : "motive-baseline";
  const std::vector<Row> mid = {
      {"HeadTop", "head", nullptr, 0.0, 0.165, -0.005},
      {"HeadFront", "head", nullptr, 0.0, 0.105, 0.105},
      {"HeadSide", "head", nullptr, 0.085, 0.100, 0.005},
      {"BackTop", "spine3", "neck", 0.0, -0.015, -0.095},
      {"Chest", "spine3", nullptr, 0.0, 0.040, 0.135},
      {"BackLeft", "spine3", nullptr, 0.085, -0.030, -0.125},
      {"BackRight", "spine3", nullptr, -0.095, 0.020, -0.120},
      {"WaistLFront", "pelvis", "left_hip", 0.035, 0.085, 0.115},
      {"WaistRFront", "pelvis", "right_hip", -0.035, 0.085, 0.115},
      {"WaistLBack", "pelvis", "left_hip", -0.010, 0.095, -0.110},
      {"WaistRBack", "pelvis", "right_hip", 0.010, 0.095, -0.110},
  };
  const std::vector<Row> side = {
      {"ShoulderTop", "left_collar", "left_shoulder", 0.0, 0.070, 0.0},
      {"ShoulderBack", "left_collar", "left_shoulder", -0.035, 0.035, -0.085},
      {"UArmHigh", "left_shoulder", nullptr, 0.120, 0.030, -0.045},
      {"ElbowOut", "left_shoulder", "left_elbow", 0.0, 0.030, -0.040},
      {"WristOut", "left_elbow", "left_wrist", -0.010, 0.0, 0.032},
      {"WristIn", "left_elbow", "left_wrist", -0.010, 0.0, -0.032},
      {"HandOut", "left_wrist", nullptr, 0.070, 0.020, -0.035},
      {"Thigh", "left_hip", nullptr, 0.075, -0.220, 0.025},
      {"KneeOut", "left_hip", "left_knee", 0.050, 0.0, 0.0},
      {"Shin", "left_knee", nullptr, 0.010, -0.180, 0.055},
      {"AnkleOut", "left_knee", "left_ankle", 0.045, 0.0, 0.0},
      {"Heel", "left_ankle", nullptr, 0.0, -0.045, -0.065},
      {"ToeOut", "left_ankle", "left_foot", 0.040, 0.0, 0.0},
      {"ToeIn", "left_ankle", "left_foot", -0.030, 0.0, 0.025},
  };
  add_rows(&l, mid, side, "L", "R");
  if (fingers) {
    // A tip marker past each finger's last joint (along +x for the left hand in the T-pose).
    const std::vector<Row> tips = {
        {"ThumbTip", "left_thumb3", nullptr, 0.020, -0.008, 0.012},
        {"IndexTip", "left_index3", nullptr, 0.022, 0.004, 0.0},
        {"MiddleTip", "left_middle3", nullptr, 0.024, 0.004, 0.0},
        {"RingTip", "left_ring3", nullptr, 0.022, 0.004, 0.0},
        {"PinkyTip", "left_pinky3", nullptr, 0.018, 0.004, 0.0},
    };
    add_rows(&l, {}, tips, "L", "R");
  }
  return l;
}

// The 67 names of the SOMA/MoSh test layout (C7, CLAV, STRN, T10, MBLLY and 31 per side).
MarkerLayout mosh_layout() {
  MarkerLayout l;
  l.name = "mosh";
  const std::vector<Row> mid = {
      {"C7", "spine3", "neck", 0.0, -0.010, -0.095},
      {"CLAV", "spine3", "neck", 0.0, -0.060, 0.075},
      {"STRN", "spine3", nullptr, 0.0, -0.020, 0.140},
      {"T10", "spine2", nullptr, 0.0, 0.0, -0.120},
      {"MBLLY", "spine1", nullptr, 0.0, -0.020, 0.140},
  };
  const std::vector<Row> side = {
      {"FHD", "head", nullptr, 0.045, 0.125, 0.095},
      {"BHD", "head", nullptr, 0.045, 0.110, -0.090},
      {"CHEECK", "head", nullptr, 0.060, 0.030, 0.080},
      {"SHO", "left_collar", "left_shoulder", 0.0, 0.060, -0.010},
      {"UPA", "left_shoulder", nullptr, 0.130, 0.035, -0.030},
      {"ELB", "left_shoulder", "left_elbow", 0.0, 0.025, -0.040},
      {"ELBIN", "left_shoulder", "left_elbow", 0.0, -0.030, 0.025},
      {"FRM", "left_elbow", nullptr, 0.120, 0.035, -0.020},
      {"WRA", "left_elbow", "left_wrist", -0.010, 0.0, 0.032},
      {"WRB", "left_elbow", "left_wrist", -0.010, 0.0, -0.032},
      {"FIN", "left_wrist", nullptr, 0.085, 0.020, -0.020},
      {"THMB", "left_wrist", nullptr, 0.045, 0.010, 0.045},
      {"SCAP", "left_collar", nullptr, 0.080, -0.020, -0.110},
      {"BAK", "spine2", nullptr, 0.090, 0.040, -0.110},
      {"BUST", "spine3", nullptr, 0.090, -0.050, 0.120},
      {"FWT", "pelvis", "left_hip", 0.030, 0.085, 0.110},
      {"BWT", "pelvis", "left_hip", -0.045, 0.095, -0.110},
      {"NWST", "spine1", nullptr, 0.130, 0.0, 0.040},
      {"BUM", "pelvis", "left_hip", -0.010, -0.060, -0.125},
      {"RSTBEEF", "pelvis", "left_hip", 0.090, 0.020, -0.030},
      {"THI", "left_hip", nullptr, 0.080, -0.200, 0.010},
      {"FTHI", "left_hip", nullptr, 0.020, -0.160, 0.090},
      {"FTHIIN", "left_hip", nullptr, -0.050, -0.250, 0.060},
      {"KNE", "left_hip", "left_knee", 0.050, 0.0, 0.0},
      {"KNEIN", "left_hip", "left_knee", -0.050, 0.0, 0.0},
      {"SHIN", "left_knee", nullptr, 0.010, -0.180, 0.055},
      {"ANK", "left_knee", "left_ankle", 0.045, 0.0, 0.0},
      {"HEE", "left_ankle", nullptr, 0.0, -0.045, -0.065},
      {"MT1", "left_ankle", "left_foot", -0.030, 0.0, -0.010},
      {"MT5", "left_ankle", "left_foot", 0.040, 0.0, -0.020},
      {"TOE", "left_ankle", "left_foot", 0.0, 0.010, 0.050},
  };
  add_rows(&l, mid, side, "L", "R");
  return l;
}

// OpenSim's walking gait set (walking2.c3d): Plug-in-Gait trunk and pelvis markers, thigh and
// shank clusters, femoral condyles, malleoli, foot markers and the computed joint centres.
MarkerLayout gait_layout() {
  MarkerLayout l;
  l.name = "opensim-gait";
  const std::vector<Row> mid = {
      {"T10", "spine2", nullptr, 0.0, 0.0, -0.12},
      {"C7", "spine3", "neck", 0.0, -0.010, -0.095},
      {"STRN", "spine3", nullptr, 0.0, -0.020, 0.140},
      {"CLAV", "spine3", "neck", 0.0, -0.060, 0.075},
  };
  const std::vector<Row> side = {
      {"ASI", "pelvis", "left_hip", 0.030, 0.085, 0.110},
      {"PSI", "pelvis", "left_hip", -0.055, 0.100, -0.100},
      {"FHD", "head", nullptr, 0.045, 0.125, 0.095},
      {"BHD", "head", nullptr, 0.045, 0.110, -0.090},
      {"TH1", "left_hip", nullptr, 0.080, -0.150, 0.020},
      {"TH2", "left_hip", nullptr, 0.085, -0.220, 0.050},
      {"TH3", "left_hip", nullptr, 0.080, -0.250, -0.010},
      {"TB1", "left_knee", nullptr, 0.070, -0.120, 0.030},
      {"TB2", "left_knee", nullptr, 0.075, -0.200, 0.050},
      {"TB3", "left_knee", nullptr, 0.070, -0.220, 0.0},
      {"LFC", "left_hip", "left_knee", 0.050, 0.0, 0.0},
      {"MFC", "left_hip", "left_knee", -0.050, 0.0, 0.0},
      {"LMAL", "left_knee", "left_ankle", 0.040, 0.0, 0.0},
      {"MMAL", "left_knee", "left_ankle", -0.035, 0.0, 0.0},
      {"CAL", "left_ankle", nullptr, 0.0, -0.045, -0.065},
      {"MT1", "left_ankle", "left_foot", -0.030, 0.0, -0.010},
      {"MT2", "left_ankle", "left_foot", 0.005, 0.015, 0.0},
      {"HJC", "left_hip", nullptr, 0.0, 0.0, 0.0},
      {"KJC", "left_knee", nullptr, 0.0, 0.0, 0.0},
      {"AJC", "left_ankle", nullptr, 0.0, 0.0, 0.0},
  };
  add_rows(&l, mid, side, "L", "R");
  return l;
}

std::string joint_text(int j) { return std::string(motion::kJointNames[static_cast<size_t>(j)]); }

}  // namespace

int MarkerLayout::find(const std::string& marker_name) const {
  for (int m = 0; m < size(); ++m) {
    if (markers[static_cast<size_t>(m)].name == marker_name) return m;
  }
  return -1;
}

std::vector<std::string> builtin_layout_names() {
  return {"motive-baseline", "motive-baseline-fingers", "mosh", "opensim-gait"};
}

MarkerLayout builtin_layout(const std::string& name) {
  if (name == "motive-baseline") return motive_baseline(false);
  if (name == "motive-baseline-fingers") return motive_baseline(true);
  if (name == "mosh") return mosh_layout();
  if (name == "opensim-gait") return gait_layout();
  std::string known;
  for (const auto& n : builtin_layout_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown marker layout '" + name + "' (built in: " + known + ")");
}

MarkerLayout load_layout(const std::string& name_or_path) {
  for (const auto& n : builtin_layout_names()) {
    if (n == name_or_path) return builtin_layout(n);
  }
  const std::filesystem::path path(name_or_path);
  if (!std::filesystem::exists(path)) {
    std::string known;
    for (const auto& n : builtin_layout_names()) known += (known.empty() ? "" : ", ") + n;
    throw Error(name_or_path, "no such layout file, and not a built-in layout (" + known + ")");
  }
  const nlohmann::json j = io::read_config(path);
  MarkerLayout l;
  l.name = j.value("name", path.stem().string());
  if (j.contains("skin_distance")) {
    if (!j["skin_distance"].is_number()) throw Error(path.string(), "skin_distance must be a number");
    l.skin_distance = j["skin_distance"].get<double>();
  }
  if (!j.contains("markers") || !j["markers"].is_array() || j["markers"].empty()) {
    throw Error(path.string(), "needs a non-empty list 'markers'");
  }
  auto joint_of = [&](const nlohmann::json& v, const std::string& marker, const char* key) {
    int idx = -1;
    if (v.is_number_integer()) idx = v.get<int>();
    else if (v.is_string()) idx = motion::joint_index(v.get<std::string>());
    if (idx < 0 || idx >= motion::kNumJoints) {
      throw Error(path.string(), "marker '" + marker + "': " + key + " " + v.dump() +
                                     " is not an SMPL-X joint name or index 0-54");
    }
    return idx;
  };
  for (size_t i = 0; i < j["markers"].size(); ++i) {
    const nlohmann::json& m = j["markers"][i];
    MarkerSpec s;
    if (!m.is_object() || !m.contains("name") || !m["name"].is_string()) {
      throw Error(path.string(), "markers[" + std::to_string(i) + "] needs a string 'name'");
    }
    s.name = m["name"].get<std::string>();
    if (l.find(s.name) >= 0) throw Error(path.string(), "marker '" + s.name + "' is listed twice");
    if (m.contains("joint")) s.joint = joint_of(m["joint"], s.name, "joint");
    if (m.contains("at")) s.at = joint_of(m["at"], s.name, "at");
    if (m.contains("vertex")) {
      if (!m["vertex"].is_number_integer() || m["vertex"].get<int>() < 0) {
        throw Error(path.string(), "marker '" + s.name + "': vertex must be a non-negative integer");
      }
      s.vertex = m["vertex"].get<int>();
    }
    if (m.contains("offset")) {
      const auto& o = m["offset"];
      if (!o.is_array() || o.size() != 3 || !o[0].is_number() || !o[1].is_number() || !o[2].is_number()) {
        throw Error(path.string(), "marker '" + s.name + "': offset must be [x, y, z] in metres");
      }
      s.offset = Eigen::Vector3d(o[0].get<double>(), o[1].get<double>(), o[2].get<double>());
    }
    if (s.joint < 0 && s.vertex < 0) {
      throw Error(path.string(), "marker '" + s.name + "' needs a joint or a vertex");
    }
    l.markers.push_back(s);
  }
  return l;
}

void write_layout(const std::filesystem::path& path, const MarkerLayout& layout) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << layout.name;
  out << YAML::Key << "skin_distance" << YAML::Value << layout.skin_distance;
  out << YAML::Key << "markers" << YAML::Value << YAML::BeginSeq;
  for (const MarkerSpec& s : layout.markers) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << s.name;
    if (s.joint >= 0) out << YAML::Key << "joint" << YAML::Value << joint_text(s.joint);
    if (s.at >= 0) out << YAML::Key << "at" << YAML::Value << joint_text(s.at);
    if (s.vertex >= 0) out << YAML::Key << "vertex" << YAML::Value << s.vertex;
    out << YAML::Key << "offset" << YAML::Value << YAML::Flow << YAML::BeginSeq << s.offset.x()
        << s.offset.y() << s.offset.z() << YAML::EndSeq;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  write_file_atomic(path, std::string(out.c_str()) + "\n");
}

ResolvedLayout resolve_layout(const MarkerLayout& layout, const body::BodyModel& model,
                              const Eigen::VectorXd& betas) {
  const motion::RowMatrixXd J = body::shaped_joints(model, betas);
  motion::RowMatrixXd vertices;
  ResolvedLayout r;
  for (const MarkerSpec& s : layout.markers) {
    int joint = s.joint;
    Eigen::Vector3d point;
    int at = joint;
    if (s.vertex >= 0 && (model.has_mesh() || joint < 0)) {
      if (!model.has_mesh()) {
        throw Error(layout.name, "marker '" + s.name + "' names vertex " + std::to_string(s.vertex) +
                                     " but body '" + model.name + "' has no mesh (use the SMPL-X model)");
      }
      if (s.vertex >= model.num_vertices()) {
        throw Error(layout.name, "marker '" + s.name + "': vertex " + std::to_string(s.vertex) +
                                     " is past the body's " + std::to_string(model.num_vertices()) + " vertices");
      }
      if (vertices.size() == 0) vertices = body::shaped_vertices(model, betas, {});
      if (joint < 0) {
        double best = -1.0;
        for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(model.weights, s.vertex); it; ++it) {
          if (it.value() > best) best = it.value(), joint = static_cast<int>(it.col());
        }
      }
      // Pushed out along the direction from the joint, the vertex normal's stand-in for a
      // point on a limb; the layout's offset then adds to it.
      const Eigen::Vector3d v = vertices.row(s.vertex).transpose();
      const Eigen::Vector3d jp = J.row(joint).transpose();
      const Eigen::Vector3d out = (v - jp).norm() > 1e-9 ? Eigen::Vector3d((v - jp).normalized()) : Eigen::Vector3d::Zero();
      point = v + layout.skin_distance * out + s.offset;
      at = joint;
    } else {
      at = s.at >= 0 ? s.at : joint;
      point = J.row(at).transpose() + s.offset;
    }
    r.names.push_back(s.name);
    r.joint.push_back(joint);
    r.offset.push_back(point - J.row(joint).transpose());
    r.at.push_back(at);
    r.local.push_back(point - J.row(at).transpose());
  }
  return r;
}

motion::RowMatrixXd marker_positions(const body::BodyModel& model, const Eigen::VectorXd& betas,
                                     const ResolvedLayout& layout, const motion::RowMatrixXd& poses,
                                     const motion::RowMatrixXd& trans) {
  const int T = static_cast<int>(poses.rows());
  const int M = layout.size();
  motion::RowMatrixXd out(T, 3 * M);
  body::BodyState state;
  for (int t = 0; t < T; ++t) {
    const Eigen::Vector3d tr = trans.rows() ? Eigen::Vector3d(trans.row(t).transpose()) : Eigen::Vector3d::Zero();
    body::forward_kinematics(model, betas, poses.row(t).transpose(), tr, &state);
    for (int m = 0; m < M; ++m) {
      const int j = layout.joint[static_cast<size_t>(m)];
      const Eigen::Vector3d p = state.global_rot[static_cast<size_t>(j)] * layout.offset[static_cast<size_t>(m)] +
                                state.joints.row(j).transpose();
      out.block<1, 3>(t, 3 * m) = p.transpose();
    }
  }
  return out;
}

}  // namespace sh::mocap
