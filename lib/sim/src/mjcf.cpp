// MJCF text for MuJoCo 2.2.2 from a RobotModel, and the official file adapted.
#include "sh/sim/mjcf.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/robot/load.h"

namespace sh::sim {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const motion::Quat& q) {
  return num(q[0]) + " " + num(q[1]) + " " + num(q[2]) + " " + num(q[3]);
}

// The floor and a light; contype 0 / conaffinity 1 so robot geoms (contype 1, conaffinity 0)
// touch the floor and never each other (self-collision is the retargeter's concern and would
// cost most of the step time).
std::string floor_xml(const MjcfOptions& o, const std::string& indent) {
  return indent + "<light name=\"sh_light\" pos=\"0 0 3\" dir=\"0 0 -1\" directional=\"true\"/>\n" +
         indent + "<geom name=\"sh_floor\" type=\"plane\" size=\"20 20 0.1\" contype=\"0\" conaffinity=\"1\" " +
         "condim=\"3\" friction=\"" + num(o.floor_friction) + " 0.005 0.0001\" rgba=\"0.8 0.85 0.8 1\"/>\n";
}

const char* geom_type(robot::GeomType t) {
  switch (t) {
    case robot::GeomType::kSphere: return "sphere";
    case robot::GeomType::kCapsule: return "capsule";
    case robot::GeomType::kCylinder: return "cylinder";
    case robot::GeomType::kBox: return "box";
  }
  return "sphere";
}

std::string geom_size(const robot::Geom& g) {
  switch (g.type) {
    case robot::GeomType::kSphere: return num(g.size.x());
    case robot::GeomType::kCapsule:
    case robot::GeomType::kCylinder: return num(g.size.x()) + " " + num(g.size.y());
    case robot::GeomType::kBox: return vec(g.size);
  }
  return num(g.size.x());
}

bool empty_body(const robot::RobotModel& m, int b, const std::vector<std::vector<int>>& children) {
  const robot::Body& body = m.bodies[b];
  if (body.joint >= 0 || body.mass > 0 || !body.geoms.empty() || !children[b].empty()) return false;
  for (const robot::Site& s : m.sites)
    if (s.body == b) return false;
  return true;
}

void write_body(const robot::RobotModel& m, int b, const std::vector<std::vector<int>>& children,
                const MjcfOptions& o, int depth, std::ostringstream& out) {
  const robot::Body& body = m.bodies[b];
  const std::string in(2 * depth, ' ');
  const Eigen::Vector3d pos = b == 0 ? m.base_pos0 : body.pos;
  const motion::Quat q = b == 0 ? m.base_quat0 : body.quat;
  out << in << "<body name=\"" << body.name << "\" pos=\"" << vec(pos) << "\" quat=\"" << quat(q) << "\">\n";
  if (b == 0) out << in << "  <freejoint name=\"floating_base_joint\"/>\n";
  if (body.joint >= 0) {
    const robot::Joint& j = m.joints[body.joint];
    out << in << "  <joint name=\"" << j.name << "\" type=\"hinge\" pos=\"" << vec(j.anchor) << "\" axis=\""
        << vec(j.axis) << "\"";
    if (j.limited()) out << " range=\"" << num(j.lower) << " " << num(j.upper) << "\"";
    out << " armature=\"" << num(j.armature) << "\" damping=\"" << num(j.damping + o.joint_damping) << "\"/>\n";
  }
  if (body.mass > 0) {
    const Eigen::Matrix3d& I = body.inertia;
    out << in << "  <inertial pos=\"" << vec(body.com) << "\" mass=\"" << num(body.mass) << "\" fullinertia=\""
        << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " "
        << num(I(0, 2)) << " " << num(I(1, 2)) << "\"/>\n";
  } else if (body.joint >= 0 || b == 0) {
    throw std::invalid_argument("body '" + body.name + "' moves but has no mass");
  }
  for (const robot::Geom& g : body.geoms) {
    out << in << "  <geom type=\"" << geom_type(g.type) << "\" size=\"" << geom_size(g) << "\" pos=\"" << vec(g.pos)
        << "\" quat=\"" << quat(g.quat) << "\"/>\n";
  }
  for (const robot::Site& s : m.sites)
    if (s.body == b)
      out << in << "  <site name=\"" << s.name << "\" pos=\"" << vec(s.pos) << "\" quat=\"" << quat(s.quat)
          << "\" size=\"0.01\"/>\n";
  for (int c : children[b])
    if (!empty_body(m, c, children)) write_body(m, c, children, o, depth + 1, out);
  out << in << "</body>\n";
}

}  // namespace

// 2.2.2 has no load-from-string: the text goes through a virtual file system.
mjModel* load_mjcf_text(const std::string& text, const std::string& what) {
  auto vfs = std::make_unique<mjVFS>();  // ~ 2 MB of fixed arrays: never on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "sh_sim_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(text.size())) != 0)
    throw sh::Error(what, "cannot place the model text in MuJoCo's VFS");
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], text.data(), text.size());
  char err[1000] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!m) throw sh::Error(what, std::string("MuJoCo 2.2.2 rejects the model: ") + err);
  return m;
}

std::string mjcf_from_model(const robot::RobotModel& model, const MjcfOptions& options) {
  if (model.bodies.empty()) throw std::invalid_argument("robot model has no bodies");
  std::vector<std::vector<int>> children(model.bodies.size());
  for (int b = 1; b < model.nbody(); ++b) children[model.bodies[b].parent].push_back(b);
  std::ostringstream out;
  out << "<mujoco model=\"" << model.name << "_sim\">\n"
      << "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n"
      << "  <option timestep=\"" << num(options.timestep) << "\" integrator=\"Euler\"/>\n"
      << "  <size njmax=\"600\" nconmax=\"150\"/>\n"
      << "  <default>\n"
      << "    <geom contype=\"1\" conaffinity=\"0\" condim=\"3\" friction=\"1 0.005 0.0001\" rgba=\"0.6 0.6 0.65 1\"/>\n"
      << "  </default>\n"
      << "  <worldbody>\n";
  if (options.floor) out << floor_xml(options, "    ");
  write_body(model, 0, children, options, 2, out);
  out << "  </worldbody>\n</mujoco>\n";
  return out.str();
}

std::string adapt_official_mjcf(const std::filesystem::path& path, const MjcfOptions& options) {
  std::string text = robot::adapt_mjcf_for_mujoco222(sh::read_file(path), path.parent_path(), path.string());
  const std::size_t wb = text.find("<worldbody>");
  if (wb == std::string::npos) throw sh::Error(path.string(), "no <worldbody> element");
  const std::size_t after = wb + std::string("<worldbody>").size();
  std::string extra = "\n";
  if (options.floor) extra += floor_xml(options, "    ");
  text.insert(after, extra);
  // Contact buffers: 2.2.2 sizes them from <size>; add one if the file has none.
  if (text.find("<size") == std::string::npos) {
    const std::size_t c = text.find("<worldbody>");
    text.insert(c, "<size njmax=\"600\" nconmax=\"150\"/>\n  ");
  }
  return text;
}

}  // namespace sh::sim
