// MJCF reader (the subset load.h lists). Follows MuJoCo's compiler where it matters for
// kinematics: <compiler angle> (degrees unless "radian") applies to hinge ranges, euler and
// axisangle; <default> classes nest and are picked by class= or the nearest childclass=;
// bodies and joints come out depth first in file order, which is MuJoCo's qpos order.
// Not done: inertia inferred from geoms (a body without <inertial> has zero mass), <include>,
// <frame>, <replicate>, slide and ball joints (rejected with an error).
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "sh/robot/load.h"
#include "xml_util.h"

namespace sh::robot {
namespace {

using tinyxml2::XMLElement;
namespace fs = std::filesystem;
using detail::fail;

// Per class: element tag -> attribute -> value (already merged with the parent classes).
using ClassDefaults = std::map<std::string, std::map<std::string, std::string>>;

struct Ctx {
  fs::path file;
  bool degrees = true;
  bool autolimits = true;  // MuJoCo >= 3's default: a range alone makes a joint limited
  std::string eulerseq = "xyz";
  fs::path meshdir;
  std::map<std::string, ClassDefaults> classes;
  std::map<std::string, fs::path> mesh_files;  // asset name -> resolved file
  RobotModel* model = nullptr;
};

bool streq(const char* a, const char* b) { return a && b && std::string(a) == b; }

void read_defaults(Ctx& c, const XMLElement* def, const ClassDefaults& inherited,
                   bool top) {
  const char* cls = def->Attribute("class");
  std::string name = cls ? cls : (top ? "main" : "");
  if (name.empty()) fail(c.file, def, "a nested <default> needs a class name");
  if (c.classes.count(name)) fail(c.file, def, "default class '" + name + "' defined twice");
  ClassDefaults mine = inherited;
  for (const XMLElement* e = def->FirstChildElement(); e; e = e->NextSiblingElement()) {
    if (streq(e->Name(), "default")) continue;
    auto& attrs = mine[e->Name()];
    for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
      attrs[a->Name()] = a->Value();
    }
  }
  c.classes[name] = mine;
  for (const XMLElement* e = def->FirstChildElement("default"); e;
       e = e->NextSiblingElement("default")) {
    read_defaults(c, e, mine, false);
  }
}

// Attribute of `e` (tag as in the defaults), else from its class, else nullptr.
const char* attr(const Ctx& c, const XMLElement* e, const std::string& cls, const char* name) {
  if (const char* v = e->Attribute(name)) return v;
  const char* own = e->Attribute("class");
  const std::string use = own ? own : cls;
  auto it = c.classes.find(use);
  if (it == c.classes.end()) {
    if (own) fail(c.file, e, std::string("unknown default class '") + own + "'");
    return nullptr;
  }
  auto tag = it->second.find(e->Name());
  if (tag == it->second.end()) return nullptr;
  auto a = tag->second.find(name);
  return a == tag->second.end() ? nullptr : a->second.c_str();
}

double angle_value(const Ctx& c, double v) { return c.degrees ? v * M_PI / 180.0 : v; }

// The frame orientation of e (quat / axisangle / euler / xyaxes / zaxis; at most one).
Quat orientation(const Ctx& c, const XMLElement* e, const std::string& cls) {
  const char* keys[] = {"quat", "axisangle", "euler", "xyaxes", "zaxis"};
  int found = -1;
  const char* text = nullptr;
  for (int k = 0; k < 5; ++k) {
    if (const char* v = e->Attribute(keys[k])) {
      if (found >= 0) fail(c.file, e, "more than one orientation attribute");
      found = k;
      text = v;
    }
  }
  if (found < 0) {  // a class may give quat
    if (const char* v = attr(c, e, cls, "quat")) {
      found = 0;
      text = v;
    }
  }
  switch (found) {
    case 0: {
      const auto q = detail::parse_numbers(c.file, e, "quat", text, 4);
      const Quat r(q[0], q[1], q[2], q[3]);
      if (!(r.norm() > 1e-12)) fail(c.file, e, "quat is zero");
      return r.normalized();
    }
    case 1: {
      const auto a = detail::parse_numbers(c.file, e, "axisangle", text, 4);
      const Eigen::Vector3d axis(a[0], a[1], a[2]);
      if (!(axis.norm() > 1e-12)) fail(c.file, e, "axisangle has a zero axis");
      return detail::to_quat(
          Eigen::Quaterniond(Eigen::AngleAxisd(angle_value(c, a[3]), axis.normalized())));
    }
    case 2: {
      const auto a = detail::parse_numbers(c.file, e, "euler", text, 3);
      Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
      for (int i = 0; i < 3; ++i) {
        const char ch = c.eulerseq[i];
        const int ax = std::tolower(ch) - 'x';
        const Eigen::Quaterniond r(
            Eigen::AngleAxisd(angle_value(c, a[i]), Eigen::Vector3d::Unit(ax)));
        // lower case: about the rotated (body) axes; upper case: about the fixed axes.
        q = std::islower(ch) ? q * r : r * q;
      }
      return detail::to_quat(q);
    }
    case 3: {
      const auto a = detail::parse_numbers(c.file, e, "xyaxes", text, 6);
      Eigen::Vector3d x(a[0], a[1], a[2]), y(a[3], a[4], a[5]);
      if (!(x.norm() > 1e-12)) fail(c.file, e, "xyaxes has a zero x axis");
      x.normalize();
      y -= x * x.dot(y);
      if (!(y.norm() > 1e-12)) fail(c.file, e, "xyaxes: y is parallel to x");
      y.normalize();
      Eigen::Matrix3d R;
      R << x, y, x.cross(y);
      return detail::to_quat(Eigen::Quaterniond(R));
    }
    case 4: {
      const auto a = detail::parse_numbers(c.file, e, "zaxis", text, 3);
      const Eigen::Vector3d z(a[0], a[1], a[2]);
      if (!(z.norm() > 1e-12)) fail(c.file, e, "zaxis is zero");
      return detail::to_quat(
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z.normalized()));
    }
    default:
      return Quat(1, 0, 0, 0);
  }
}

Eigen::Vector3d position(const Ctx& c, const XMLElement* e, const std::string& cls) {
  const char* p = attr(c, e, cls, "pos");
  return p ? detail::parse_vec3(c.file, e, "pos", p) : Eigen::Vector3d::Zero();
}

void read_inertial(const Ctx& c, const XMLElement* in, const std::string& cls, Body* b) {
  const char* mass = attr(c, in, cls, "mass");
  if (!mass) fail(c.file, in, "needs a mass");
  b->mass = detail::parse_numbers(c.file, in, "mass", mass, 1)[0];
  if (b->mass < 0) fail(c.file, in, "negative mass");
  b->com = position(c, in, cls);
  const char* diag = attr(c, in, cls, "diaginertia");
  const char* full = attr(c, in, cls, "fullinertia");
  if (diag && full) fail(c.file, in, "has both diaginertia and fullinertia");
  if (diag) {
    const auto d = detail::parse_numbers(c.file, in, "diaginertia", diag, 3);
    const Eigen::Matrix3d R = detail::quat_matrix(orientation(c, in, cls));
    b->inertia = R * Eigen::Vector3d(d[0], d[1], d[2]).asDiagonal() * R.transpose();
  } else if (full) {
    const auto f = detail::parse_numbers(c.file, in, "fullinertia", full, 6);  // xx yy zz xy xz yz
    b->inertia << f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2];
  } else {
    fail(c.file, in, "needs diaginertia or fullinertia");
  }
}

void read_joint(Ctx& c, const XMLElement* e, const std::string& cls, int body_index,
                bool is_root) {
  RobotModel& m = *c.model;
  Body& body = m.bodies[body_index];
  const bool freejoint = streq(e->Name(), "freejoint");
  const char* type_text = freejoint ? "free" : attr(c, e, cls, "type");
  const std::string type = type_text ? type_text : "hinge";
  if (type == "free") {
    if (!is_root) fail(c.file, e, "a free joint is only allowed on the root body");
    return;
  }
  if (type == "slide" || type == "ball") {
    fail(c.file, e, "unsupported joint type '" + type + "' (only hinge and free joints)");
  }
  if (type != "hinge") fail(c.file, e, "unknown joint type '" + type + "'");
  if (is_root) fail(c.file, e, "the root body is the floating base: it cannot have a hinge");
  if (body.joint >= 0) {
    fail(c.file, e, "body '" + body.name + "' has more than one joint (not supported)");
  }
  const char* name = e->Attribute("name");
  if (!name || !*name) fail(c.file, e, "a hinge joint needs a name");
  if (m.joint_index(name) >= 0) fail(c.file, e, std::string("duplicate joint name '") + name + "'");
  Joint j;
  j.name = name;
  j.body = body_index;
  if (const char* ax = attr(c, e, cls, "axis")) j.axis = detail::parse_vec3(c.file, e, "axis", ax);
  if (!(j.axis.norm() > 1e-12)) fail(c.file, e, "axis is zero");
  j.axis.normalize();
  j.anchor = position(c, e, cls);
  const char* range = attr(c, e, cls, "range");
  const char* limited = attr(c, e, cls, "limited");
  const std::string lim = limited ? limited : "auto";
  if (lim != "true" && lim != "false" && lim != "auto") {
    fail(c.file, e, "attribute limited=\"" + lim + "\" is not true / false / auto");
  }
  if (lim == "true" && !range) fail(c.file, e, "limited=\"true\" without a range");
  // limited="auto" follows compiler autolimits; with autolimits="false" (MuJoCo 2.x rules) a
  // range counts only with limited="true".
  if (range && (lim == "true" || (lim == "auto" && c.autolimits))) {
    const auto r = detail::parse_numbers(c.file, e, "range", range, 2);
    j.lower = angle_value(c, r[0]);
    j.upper = angle_value(c, r[1]);
    if (j.lower > j.upper) fail(c.file, e, "range lower > upper");
  }
  const char* frc = attr(c, e, cls, "actuatorfrcrange");
  const char* frc_limited = attr(c, e, cls, "actuatorfrclimited");
  const bool frc_on = !frc_limited || std::string(frc_limited) != "false";
  if (frc_limited && !streq(frc_limited, "true") && !streq(frc_limited, "false") &&
      !streq(frc_limited, "auto")) {
    fail(c.file, e, std::string("attribute actuatorfrclimited=\"") + frc_limited +
                        "\" is not true / false / auto");
  }
  if (frc && frc_on) {
    const auto r = detail::parse_numbers(c.file, e, "actuatorfrcrange", frc, 2);
    if (r[0] > r[1]) fail(c.file, e, "actuatorfrcrange lower > upper");
    j.effort_limit = std::max(std::abs(r[0]), std::abs(r[1]));
  }
  if (const char* a = attr(c, e, cls, "armature")) {
    j.armature = detail::parse_numbers(c.file, e, "armature", a, 1)[0];
  }
  if (const char* d = attr(c, e, cls, "damping")) {
    j.damping = detail::parse_numbers(c.file, e, "damping", d, 1)[0];
  }
  body.joint = m.nq();
  m.joints.push_back(j);
}

// z axis along `dir` (unit); used for fromto.
Quat z_towards(const Eigen::Vector3d& dir) {
  return detail::to_quat(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir));
}

void read_geom(const Ctx& c, const XMLElement* e, const std::string& cls, Body* b) {
  const char* type_text = attr(c, e, cls, "type");
  const std::string type = type_text ? type_text : "sphere";
  const Eigen::Vector3d pos = position(c, e, cls);
  const Quat quat = orientation(c, e, cls);
  if (type == "mesh") {
    const char* mesh = attr(c, e, cls, "mesh");
    if (!mesh) fail(c.file, e, "a mesh geom needs mesh=");
    auto it = c.mesh_files.find(mesh);
    if (it == c.mesh_files.end()) fail(c.file, e, std::string("unknown mesh '") + mesh + "'");
    // The same mesh often appears twice (a visual and a collider copy): keep one visual.
    for (const Visual& v : b->visuals) {
      if (v.mesh == mesh && v.pos == pos && v.quat == quat) return;
    }
    Visual v;
    v.mesh = mesh;
    v.file = it->second.string();
    v.pos = pos;
    v.quat = quat;
    b->visuals.push_back(v);
    return;
  }
  if (type == "plane" || type == "hfield" || type == "ellipsoid" || type == "sdf") return;
  Geom g;
  if (type == "sphere") {
    g.type = GeomType::kSphere;
  } else if (type == "capsule") {
    g.type = GeomType::kCapsule;
  } else if (type == "cylinder") {
    g.type = GeomType::kCylinder;
  } else if (type == "box") {
    g.type = GeomType::kBox;
  } else {
    fail(c.file, e, "unknown geom type '" + type + "'");
  }
  const char* size_text = attr(c, e, cls, "size");
  std::vector<double> size =
      size_text ? detail::parse_numbers(c.file, e, "size", size_text, 0) : std::vector<double>{};
  const char* fromto = e->Attribute("fromto");
  g.pos = pos;
  g.quat = quat;
  if (fromto && g.type != GeomType::kSphere) {
    const auto f = detail::parse_numbers(c.file, e, "fromto", fromto, 6);
    const Eigen::Vector3d a(f[0], f[1], f[2]), z(f[3], f[4], f[5]);
    const Eigen::Vector3d d = z - a;
    if (!(d.norm() > 1e-12)) fail(c.file, e, "fromto has zero length");
    g.pos = (a + z) / 2;
    g.quat = z_towards(d.normalized());
    if (size.empty()) fail(c.file, e, "needs a size (radius)");
    if (g.type == GeomType::kBox) {
      if (size.size() < 2) fail(c.file, e, "a fromto box needs two sizes");
      size = {size[0], size[1], d.norm() / 2};
    } else {
      size = {size[0], d.norm() / 2};
    }
  }
  const size_t need = g.type == GeomType::kSphere ? 1 : g.type == GeomType::kBox ? 3 : 2;
  if (size.size() < need) {
    fail(c.file, e, type + " geom needs " + std::to_string(need) + " size values");
  }
  for (size_t k = 0; k < need; ++k) {
    if (!(size[k] >= 0)) fail(c.file, e, "negative size");
    g.size[static_cast<Eigen::Index>(k)] = size[k];
  }
  b->geoms.push_back(g);
}

void read_body(Ctx& c, const XMLElement* e, int parent, const std::string& inherited_cls) {
  RobotModel& m = *c.model;
  const char* name = e->Attribute("name");
  if (!name || !*name) fail(c.file, e, "a body needs a name");
  if (m.body_index(name) >= 0) fail(c.file, e, std::string("duplicate body name '") + name + "'");
  const char* childclass = e->Attribute("childclass");
  if (childclass && !c.classes.count(childclass)) {
    fail(c.file, e, std::string("unknown childclass '") + childclass + "'");
  }
  const std::string cls = childclass ? childclass : inherited_cls;
  const int index = m.nbody();
  {
    Body b;
    b.name = name;
    b.parent = parent;
    const Eigen::Vector3d pos = position(c, e, inherited_cls);
    const Quat quat = orientation(c, e, inherited_cls);
    if (parent < 0) {  // the floating base: its pose is FK's input
      m.base_pos0 = pos;
      m.base_quat0 = quat;
    } else {
      b.pos = pos;
      b.quat = quat;
    }
    m.bodies.push_back(b);
  }
  int inertials = 0;
  for (const XMLElement* ch = e->FirstChildElement(); ch; ch = ch->NextSiblingElement()) {
    const std::string tag = ch->Name();
    if (tag == "inertial") {
      if (++inertials > 1) fail(c.file, ch, "more than one <inertial> in body '" + std::string(name) + "'");
      read_inertial(c, ch, cls, &m.bodies[index]);
    } else if (tag == "joint" || tag == "freejoint") {
      read_joint(c, ch, cls, index, parent < 0);
    } else if (tag == "geom") {
      read_geom(c, ch, cls, &m.bodies[index]);
    } else if (tag == "site") {
      const char* sname = ch->Attribute("name");
      if (!sname || !*sname) continue;  // an unnamed site cannot be asked for
      if (m.site_index(sname) >= 0) fail(c.file, ch, std::string("duplicate site name '") + sname + "'");
      Site s;
      s.name = sname;
      s.body = index;
      s.pos = position(c, ch, cls);
      s.quat = orientation(c, ch, cls);
      m.sites.push_back(s);
    } else if (tag == "body") {
      read_body(c, ch, index, cls);
    } else if (tag == "frame" || tag == "replicate" || tag == "include" || tag == "attach") {
      fail(c.file, ch, "<" + tag + "> is not supported");
    }
    // camera, light, plugin, composite...: nothing for kinematics.
  }
}

}  // namespace

RobotModel load_mjcf(const fs::path& path) {
  tinyxml2::XMLDocument doc;
  detail::load_xml(path, &doc);
  const XMLElement* root = doc.RootElement();
  if (!streq(root->Name(), "mujoco")) {
    detail::fail(path, root, "not an MJCF file (the root element is not <mujoco>)");
  }
  RobotModel model;
  Ctx c;
  c.file = path;
  c.model = &model;
  model.name = root->Attribute("model") ? root->Attribute("model") : path.stem().string();
  model.source = path.string();
  const fs::path dir = path.parent_path();
  fs::path meshdir = dir;
  for (const XMLElement* e = root->FirstChildElement("include"); e;
       e = e->NextSiblingElement("include")) {
    detail::fail(path, e, "<include> is not supported");
  }
  for (const XMLElement* e = root->FirstChildElement("compiler"); e;
       e = e->NextSiblingElement("compiler")) {
    if (const char* a = e->Attribute("angle")) {
      const std::string v = a;
      if (v != "radian" && v != "degree") {
        detail::fail(path, e, "angle=\"" + v + "\" is not radian / degree");
      }
      c.degrees = v == "degree";
    }
    if (const char* a = e->Attribute("autolimits")) {
      const std::string v = a;
      if (v != "true" && v != "false") {
        detail::fail(path, e, "autolimits=\"" + v + "\" is not true / false");
      }
      c.autolimits = v == "true";
    }
    if (const char* s = e->Attribute("eulerseq")) {
      std::string v = s;
      const std::string lower = [&] {
        std::string l = v;
        for (char& ch : l) ch = static_cast<char>(std::tolower(ch));
        return l;
      }();
      bool ok = v.size() == 3;
      for (char ch : lower) ok = ok && (ch == 'x' || ch == 'y' || ch == 'z');
      for (char ch : v) ok = ok && (std::islower(ch) == std::islower(v[0]));
      if (!ok) detail::fail(path, e, "eulerseq=\"" + v + "\" is not three of x y z (one case)");
      c.eulerseq = v;
    }
    const char* md = e->Attribute("meshdir");
    if (!md) md = e->Attribute("assetdir");
    if (md) {
      const fs::path p = md;
      meshdir = p.is_absolute() ? p : dir / p;
    }
  }
  c.meshdir = meshdir;
  ClassDefaults none;
  for (const XMLElement* e = root->FirstChildElement("default"); e;
       e = e->NextSiblingElement("default")) {
    read_defaults(c, e, none, true);
  }
  for (const XMLElement* asset = root->FirstChildElement("asset"); asset;
       asset = asset->NextSiblingElement("asset")) {
    for (const XMLElement* e = asset->FirstChildElement("mesh"); e;
         e = e->NextSiblingElement("mesh")) {
      const char* file = attr(c, e, "main", "file");
      if (!file) continue;  // a mesh given by vertices: nothing to draw from a file
      const fs::path f = file;
      const std::string name = e->Attribute("name") ? e->Attribute("name") : f.stem().string();
      if (c.mesh_files.count(name)) detail::fail(path, e, "duplicate mesh name '" + name + "'");
      c.mesh_files[name] = f.is_absolute() ? f : meshdir / f;
    }
  }
  std::vector<const XMLElement*> roots;
  for (const XMLElement* wb = root->FirstChildElement("worldbody"); wb;
       wb = wb->NextSiblingElement("worldbody")) {
    for (const XMLElement* b = wb->FirstChildElement("body"); b;
         b = b->NextSiblingElement("body")) {
      roots.push_back(b);
    }
  }
  if (roots.size() != 1) {
    throw Error(path.string(), "expected one root body in <worldbody> (the floating base), found " +
                                   std::to_string(roots.size()));
  }
  read_body(c, roots[0], -1, "main");
  detail::assign_g1_map(&model);
  return model;
}

}  // namespace sh::robot
