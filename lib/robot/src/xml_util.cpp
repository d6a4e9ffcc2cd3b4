#include "xml_util.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <unordered_map>

#include "sh/core/files.h"
#include "sh/robot/g1.h"

namespace sh::robot::detail {

void parse_xml(const std::string& text, const std::string& what, tinyxml2::XMLDocument* doc) {
  if (doc->Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    const char* msg = doc->ErrorStr();
    throw Error(what, std::string("malformed XML: ") + (msg ? msg : "parse error"));
  }
  if (doc->RootElement() == nullptr) throw Error(what, "malformed XML: no root element");
}

void load_xml(const std::filesystem::path& path, tinyxml2::XMLDocument* doc) {
  const std::string text = sh::read_file(path);  // sh::Error naming the path if missing
  parse_xml(text, path.string(), doc);
}

std::string describe(const tinyxml2::XMLElement* e) {
  std::string s = "line " + std::to_string(e->GetLineNum()) + ", <" + e->Name() + ">";
  if (const char* n = e->Attribute("name")) s += std::string(" '") + n + "'";
  return s;
}

void fail(const std::filesystem::path& file, const tinyxml2::XMLElement* e,
          const std::string& problem) {
  throw Error(file.string(), describe(e) + ": " + problem);
}

std::vector<double> parse_numbers(const std::filesystem::path& file,
                                  const tinyxml2::XMLElement* e, const char* attr,
                                  const char* text, int n) {
  std::vector<double> v;
  const char* p = text ? text : "";
  while (true) {
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
    if (*p == '\0') break;
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(p, &end);
    if (end == p || !std::isfinite(x) ||
        (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r')) {
      fail(file, e, std::string("attribute ") + attr + "=\"" + (text ? text : "") +
                        "\" is not a list of numbers");
    }
    v.push_back(x);
    p = end;
  }
  if (n > 0 && static_cast<int>(v.size()) != n) {
    fail(file, e, std::string("attribute ") + attr + "=\"" + (text ? text : "") + "\" needs " +
                      std::to_string(n) + " numbers, has " + std::to_string(v.size()));
  }
  return v;
}

Eigen::Vector3d parse_vec3(const std::filesystem::path& file, const tinyxml2::XMLElement* e,
                           const char* attr, const char* text) {
  const std::vector<double> v = parse_numbers(file, e, attr, text, 3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Quat to_quat(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  return Quat(n.w(), n.x(), n.y(), n.z());
}

Eigen::Quaterniond to_eigen(const Quat& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
}

Eigen::Matrix3d quat_matrix(const Quat& q) { return to_eigen(q).toRotationMatrix(); }

Quat rpy_quat(const Eigen::Vector3d& rpy) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
  return to_quat(q);
}

void assign_g1_map(RobotModel* model) {
  model->isaaclab_index.clear();
  if (model->nq() != kG1NumJoints) return;
  std::unordered_map<std::string, int> hw;
  for (int h = 0; h < kG1NumJoints; ++h) hw[kG1JointNames[h]] = h;
  std::vector<int> index(kG1NumJoints, -1);
  std::vector<bool> seen(kG1NumJoints, false);
  for (int j = 0; j < kG1NumJoints; ++j) {
    auto it = hw.find(model->joints[j].name);
    if (it == hw.end() || seen[it->second]) return;
    seen[it->second] = true;
    index[j] = kG1HardwareToIsaacLab[it->second];
  }
  model->isaaclab_index = std::move(index);
}

}  // namespace sh::robot::detail
