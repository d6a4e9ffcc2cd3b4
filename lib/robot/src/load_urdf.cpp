// URDF reader (the subset load.h lists). The link tree is walked depth first from the one link
// that is nobody's child, each link's child joints in file order; a joint's origin places the
// child link's frame in the parent's, and the hinge turns about its axis through that origin
// (URDF puts the joint frame at the child frame). Fixed joints keep their child link as a
// welded body, so every URDF link is a body (total mass as the file says).
#include <map>
#include <string>
#include <vector>

#include "sh/robot/load.h"
#include "xml_util.h"

namespace sh::robot {
namespace {

using tinyxml2::XMLElement;
namespace fs = std::filesystem;

struct LinkInfo {
  const XMLElement* el = nullptr;
  int parent_joint = -1;            // index into joints, -1 for the root
  std::vector<int> child_joints;    // file order
};

struct JointInfo {
  const XMLElement* el = nullptr;
  std::string name, type, parent, child;
};

// <origin xyz rpy> of e (either may be absent).
void origin(const fs::path& file, const XMLElement* parent, Eigen::Vector3d* pos, Quat* quat) {
  *pos = Eigen::Vector3d::Zero();
  *quat = Quat(1, 0, 0, 0);
  const XMLElement* o = parent->FirstChildElement("origin");
  if (!o) return;
  if (const char* xyz = o->Attribute("xyz")) *pos = detail::parse_vec3(file, o, "xyz", xyz);
  if (const char* rpy = o->Attribute("rpy")) {
    *quat = detail::rpy_quat(detail::parse_vec3(file, o, "rpy", rpy));
  }
}

double number(const fs::path& file, const XMLElement* e, const char* name, bool required,
              double fallback) {
  const char* v = e->Attribute(name);
  if (!v) {
    if (required) detail::fail(file, e, std::string("needs attribute ") + name);
    return fallback;
  }
  return detail::parse_numbers(file, e, name, v, 1)[0];
}

// "package://pkg/meshes/x.STL" and "file:///abs/x.STL" as paths; relative ones against the
// URDF's folder (for package:// the package is taken to be the folder holding the URDF).
fs::path mesh_path(const fs::path& dir, const std::string& filename) {
  std::string f = filename;
  const std::string pkg = "package://", fileurl = "file://";
  if (f.rfind(pkg, 0) == 0) {
    f = f.substr(pkg.size());
    const size_t slash = f.find('/');
    f = slash == std::string::npos ? f : f.substr(slash + 1);
  } else if (f.rfind(fileurl, 0) == 0) {
    f = f.substr(fileurl.size());
  }
  const fs::path p = f;
  return p.is_absolute() ? p : dir / p;
}

void read_link(const fs::path& file, const XMLElement* link, Body* b) {
  if (const XMLElement* in = link->FirstChildElement("inertial")) {
    Eigen::Vector3d pos;
    Quat quat;
    origin(file, in, &pos, &quat);
    const XMLElement* mass = in->FirstChildElement("mass");
    if (!mass) detail::fail(file, in, "needs <mass>");
    b->mass = number(file, mass, "value", true, 0.0);
    if (b->mass < 0) detail::fail(file, mass, "negative mass");
    b->com = pos;
    const XMLElement* I = in->FirstChildElement("inertia");
    if (!I) detail::fail(file, in, "needs <inertia>");
    const double ixx = number(file, I, "ixx", true, 0), iyy = number(file, I, "iyy", true, 0),
                 izz = number(file, I, "izz", true, 0), ixy = number(file, I, "ixy", false, 0),
                 ixz = number(file, I, "ixz", false, 0), iyz = number(file, I, "iyz", false, 0);
    Eigen::Matrix3d Ii;
    Ii << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
    const Eigen::Matrix3d R = detail::quat_matrix(quat);  // inertial frame -> link frame
    b->inertia = R * Ii * R.transpose();
  }
  const fs::path dir = file.parent_path();
  for (const XMLElement* v = link->FirstChildElement("visual"); v;
       v = v->NextSiblingElement("visual")) {
    const XMLElement* g = v->FirstChildElement("geometry");
    const XMLElement* mesh = g ? g->FirstChildElement("mesh") : nullptr;
    if (!mesh) continue;  // primitive visuals: the collision set carries shapes
    const char* fn = mesh->Attribute("filename");
    if (!fn) detail::fail(file, mesh, "needs a filename");
    Visual vis;
    origin(file, v, &vis.pos, &vis.quat);
    const fs::path p = mesh_path(dir, fn);
    vis.mesh = p.stem().string();
    vis.file = p.string();
    b->visuals.push_back(vis);
  }
  for (const XMLElement* col = link->FirstChildElement("collision"); col;
       col = col->NextSiblingElement("collision")) {
    const XMLElement* g = col->FirstChildElement("geometry");
    if (!g) detail::fail(file, col, "needs <geometry>");
    Geom geom;
    origin(file, col, &geom.pos, &geom.quat);
    if (const XMLElement* box = g->FirstChildElement("box")) {
      geom.type = GeomType::kBox;
      const char* size = box->Attribute("size");
      if (!size) detail::fail(file, box, "needs a size");
      geom.size = detail::parse_vec3(file, box, "size", size) / 2.0;  // full -> half extents
    } else if (const XMLElement* cyl = g->FirstChildElement("cylinder")) {
      geom.type = GeomType::kCylinder;
      geom.size = Eigen::Vector3d(number(file, cyl, "radius", true, 0),
                                  number(file, cyl, "length", true, 0) / 2.0, 0.0);
    } else if (const XMLElement* sph = g->FirstChildElement("sphere")) {
      geom.type = GeomType::kSphere;
      geom.size = Eigen::Vector3d(number(file, sph, "radius", true, 0), 0.0, 0.0);
    } else if (const XMLElement* cap = g->FirstChildElement("capsule")) {  // a common extension
      geom.type = GeomType::kCapsule;
      geom.size = Eigen::Vector3d(number(file, cap, "radius", true, 0),
                                  number(file, cap, "length", true, 0) / 2.0, 0.0);
    } else {
      continue;  // mesh colliders: not primitives
    }
    if ((geom.size.array() < 0).any()) detail::fail(file, g, "negative size");
    b->geoms.push_back(geom);
  }
}

}  // namespace

RobotModel load_urdf(const fs::path& path) {
  tinyxml2::XMLDocument doc;
  detail::load_xml(path, &doc);
  const XMLElement* robot = doc.RootElement();
  if (std::string(robot->Name()) != "robot") {
    detail::fail(path, robot, "not a URDF file (the root element is not <robot>)");
  }
  RobotModel model;
  model.name = robot->Attribute("name") ? robot->Attribute("name") : path.stem().string();
  model.source = path.string();

  std::map<std::string, LinkInfo> links;
  std::vector<std::string> link_order;
  for (const XMLElement* l = robot->FirstChildElement("link"); l;
       l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    if (!name || !*name) detail::fail(path, l, "a link needs a name");
    if (links.count(name)) detail::fail(path, l, std::string("duplicate link name '") + name + "'");
    links[name].el = l;
    link_order.push_back(name);
  }
  if (links.empty()) throw Error(path.string(), "no <link> elements");
  std::vector<JointInfo> joints;
  for (const XMLElement* j = robot->FirstChildElement("joint"); j;
       j = j->NextSiblingElement("joint")) {
    JointInfo info;
    info.el = j;
    const char* name = j->Attribute("name");
    if (!name || !*name) detail::fail(path, j, "a joint needs a name");
    info.name = name;
    for (const JointInfo& other : joints) {
      if (other.name == info.name) detail::fail(path, j, "duplicate joint name '" + info.name + "'");
    }
    const char* type = j->Attribute("type");
    if (!type) detail::fail(path, j, "needs a type");
    info.type = type;
    if (info.type == "prismatic" || info.type == "floating" || info.type == "planar") {
      detail::fail(path, j, "unsupported joint type '" + info.type +
                                "' (only revolute, continuous and fixed)");
    }
    if (info.type != "revolute" && info.type != "continuous" && info.type != "fixed") {
      detail::fail(path, j, "unknown joint type '" + info.type + "'");
    }
    const XMLElement* parent = j->FirstChildElement("parent");
    const XMLElement* child = j->FirstChildElement("child");
    if (!parent || !parent->Attribute("link")) detail::fail(path, j, "needs <parent link=...>");
    if (!child || !child->Attribute("link")) detail::fail(path, j, "needs <child link=...>");
    info.parent = parent->Attribute("link");
    info.child = child->Attribute("link");
    if (!links.count(info.parent)) {
      detail::fail(path, j, "parent link '" + info.parent + "' is not defined");
    }
    if (!links.count(info.child)) {
      detail::fail(path, j, "child link '" + info.child + "' is not defined");
    }
    LinkInfo& cl = links[info.child];
    if (cl.parent_joint >= 0) {
      detail::fail(path, j, "link '" + info.child + "' already has a parent joint");
    }
    cl.parent_joint = static_cast<int>(joints.size());
    links[info.parent].child_joints.push_back(static_cast<int>(joints.size()));
    joints.push_back(info);
  }
  std::vector<std::string> roots;
  for (const std::string& n : link_order) {
    if (links[n].parent_joint < 0) roots.push_back(n);
  }
  if (roots.size() != 1) {
    std::string list;
    for (const std::string& r : roots) list += (list.empty() ? "" : ", ") + r;
    throw Error(path.string(), "expected one root link (the floating base), found " +
                                   std::to_string(roots.size()) + (list.empty() ? "" : ": " + list));
  }

  // Depth first from the root, children in joint file order (explicit stack: no recursion
  // limits on long chains). A cycle would leave links unvisited; caught below.
  struct Item {
    std::string link;
    int parent_body;
  };
  std::vector<Item> stack{{roots[0], -1}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const LinkInfo& li = links[it.link];
    const int index = model.nbody();
    Body b;
    b.name = it.link;
    b.parent = it.parent_body;
    read_link(path, li.el, &b);
    if (li.parent_joint >= 0) {
      const JointInfo& ji = joints[li.parent_joint];
      origin(path, ji.el, &b.pos, &b.quat);
      if (ji.type != "fixed") {
        Joint jt;
        jt.name = ji.name;
        jt.body = index;
        jt.axis = Eigen::Vector3d::UnitX();  // the URDF default
        if (const XMLElement* ax = ji.el->FirstChildElement("axis")) {
          if (const char* xyz = ax->Attribute("xyz")) jt.axis = detail::parse_vec3(path, ax, "xyz", xyz);
        }
        if (!(jt.axis.norm() > 1e-12)) detail::fail(path, ji.el, "axis is zero");
        jt.axis.normalize();
        if (const XMLElement* lim = ji.el->FirstChildElement("limit")) {
          if (ji.type == "revolute") {
            jt.lower = number(path, lim, "lower", false, 0.0);
            jt.upper = number(path, lim, "upper", false, 0.0);
            if (jt.lower > jt.upper) detail::fail(path, lim, "lower > upper");
          }
          const double vel = number(path, lim, "velocity", false, 0.0);
          const double eff = number(path, lim, "effort", false, 0.0);
          if (vel > 0) jt.velocity_limit = vel;  // 0 / absent: unknown
          if (eff > 0) jt.effort_limit = eff;
        } else if (ji.type == "revolute") {
          detail::fail(path, ji.el, "a revolute joint needs <limit>");
        }
        if (const XMLElement* dyn = ji.el->FirstChildElement("dynamics")) {
          jt.damping = number(path, dyn, "damping", false, 0.0);
        }
        b.joint = model.nq();
        model.joints.push_back(jt);
      }
    } else {
      b.pos = Eigen::Vector3d::Zero();
      b.quat = Quat(1, 0, 0, 0);
    }
    model.bodies.push_back(b);
    for (auto k = li.child_joints.rbegin(); k != li.child_joints.rend(); ++k) {
      stack.push_back({joints[*k].child, index});
    }
  }
  if (model.nbody() != static_cast<int>(links.size())) {
    throw Error(path.string(), "the links do not form one tree (" +
                                   std::to_string(links.size() - model.bodies.size()) +
                                   " links unreachable from root '" + roots[0] + "')");
  }
  detail::assign_g1_map(&model);
  return model;
}

}  // namespace sh::robot
