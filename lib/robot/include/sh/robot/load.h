// Loading robot models: the built-in G1 by name, or URDF / MJCF files (parsed with tinyxml2).
// Every problem is an sh::Error "<file>: <problem>" naming the element (body, joint, link...).
//
// What the loaders read:
//  * MJCF: <compiler angle meshdir autolimits>, <default> classes (nested, class= and
//    childclass=), the <worldbody> body tree with pos and quat / axisangle / euler, hinge
//    joints (axis, pos, range, limited, armature, damping, actuatorfrcrange -> effort limit),
//    <freejoint>/free joint on the root, <inertial> (diaginertia + quat, or fullinertia),
//    primitive geoms (sphere, capsule, cylinder, box; fromto too) as collision geometry, mesh
//    geoms as visuals (<asset><mesh> names to files), sites. Slide and ball joints, or more
//    than one joint per body, are rejected.
//  * URDF: links, revolute / continuous / fixed joints (origin xyz rpy, axis, limit lower upper
//    velocity effort, dynamics damping), inertials (origin, mass, full inertia), visual meshes,
//    collision primitives (box, cylinder, sphere). Fixed joints give welded bodies. The root
//    link is the floating base. Bodies and joints are ordered depth first in file order.
// A loaded model whose joints carry the G1's 29 names gets the IsaacLab map (isaaclab_index).
#pragma once

#include <filesystem>
#include <string>

#include "sh/robot/model.h"

namespace sh::robot {

RobotModel load_urdf(const std::filesystem::path& path);
RobotModel load_mjcf(const std::filesystem::path& path);

// "g1" (also "unitree_g1", "g1_29dof"): the built-in model (g1.h); a path ending in .urdf or
// .xml / .mjcf: that file. Anything else: sh::Error naming it and listing the known names.
RobotModel load_robot(const std::string& name_or_path);

// MJCF text written for MuJoCo >= 3 made loadable by MuJoCo 2.2.2 (Debian's libmujoco-dev):
// removes actuatorfrcrange / actuatorfrclimited attributes and <jointactuatorfrc> sensors, and
// sets autolimits="true" on <compiler> (adding one if missing). If source_dir is given, a
// relative compiler meshdir / texturedir (or none) is made absolute against it, so the text can
// be loaded from MuJoCo's VFS under any name. `what` names the text in errors (malformed XML).
std::string adapt_mjcf_for_mujoco222(const std::string& xml_text,
                                     const std::filesystem::path& source_dir = {},
                                     const std::string& what = "<mjcf text>");

}  // namespace sh::robot
