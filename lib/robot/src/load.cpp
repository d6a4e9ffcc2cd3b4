// load_robot (built-in names or files) and the MuJoCo 2.2.2 adaptation of newer MJCF text.
#include "sh/robot/load.h"

#include <algorithm>
#include <cctype>
#include <string>

#include "sh/robot/g1.h"
#include "xml_util.h"

namespace sh::robot {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Attributes MuJoCo >= 2.3.7 / 3.0 added that 2.2.2 rejects, removed everywhere.
void strip(XMLElement* e) {
  e->DeleteAttribute("actuatorfrcrange");
  e->DeleteAttribute("actuatorfrclimited");
  for (XMLElement* c = e->FirstChildElement(); c;) {
    XMLElement* next = c->NextSiblingElement();
    if (std::string(c->Name()) == "jointactuatorfrc") {
      e->DeleteChild(c);  // a sensor 2.2.2 does not have
    } else {
      strip(c);
    }
    c = next;
  }
}

void absolutise(XMLElement* compiler, const char* attr, const fs::path& dir, bool add_missing) {
  const char* v = compiler->Attribute(attr);
  if (!v) {
    if (add_missing) compiler->SetAttribute(attr, dir.string().c_str());
    return;
  }
  const fs::path p = v;
  if (!p.is_absolute()) compiler->SetAttribute(attr, (dir / p).lexically_normal().string().c_str());
}

}  // namespace

RobotModel load_robot(const std::string& name_or_path) {
  const std::string n = lower(name_or_path);
  if (n == "g1" || n == "unitree_g1" || n == "g1_29dof") return g1_model();
  if (ends_with(n, ".urdf")) return load_urdf(name_or_path);
  if (ends_with(n, ".xml") || ends_with(n, ".mjcf")) return load_mjcf(name_or_path);
  throw Error(name_or_path,
              "unknown robot (known: g1, also called unitree_g1 or g1_29dof; or a .urdf, .xml "
              "or .mjcf file)");
}

std::string adapt_mjcf_for_mujoco222(const std::string& xml_text, const fs::path& source_dir,
                                     const std::string& what) {
  tinyxml2::XMLDocument doc;
  detail::parse_xml(xml_text, what, &doc);
  XMLElement* root = doc.RootElement();
  if (std::string(root->Name()) != "mujoco") {
    throw Error(what, "not an MJCF text (the root element is <" + std::string(root->Name()) +
                          ">, not <mujoco>)");
  }
  strip(root);
  XMLElement* compiler = root->FirstChildElement("compiler");
  if (!compiler) {
    compiler = doc.NewElement("compiler");
    root->InsertFirstChild(compiler);
  }
  // 2.2.2 wants limited= on every ranged joint unless autolimits is on (the 3.x default).
  compiler->SetAttribute("autolimits", "true");
  if (!source_dir.empty()) {
    const fs::path dir = fs::absolute(source_dir).lexically_normal();
    const bool has_assetdir = compiler->Attribute("assetdir") != nullptr;
    absolutise(compiler, "assetdir", dir, false);
    absolutise(compiler, "meshdir", dir, !has_assetdir);
    absolutise(compiler, "texturedir", dir, !has_assetdir);
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string(printer.CStr(), static_cast<size_t>(printer.CStrSize() > 0 ? printer.CStrSize() - 1 : 0));
}

}  // namespace sh::robot
