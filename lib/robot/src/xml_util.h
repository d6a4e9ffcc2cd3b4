// Shared by the URDF and MJCF readers: reading an XML file into tinyxml2 with errors that name
// the file, element descriptions ("line 12, joint 'knee'"), number lists and rotations.
#pragma once

#include <tinyxml2.h>

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sh/core/error.h"
#include "sh/robot/model.h"

namespace sh::robot::detail {

// Reads and parses `path`; sh::Error "<path>: ..." if missing, unreadable or malformed.
void load_xml(const std::filesystem::path& path, tinyxml2::XMLDocument* doc);
// Parses text; sh::Error "<what>: malformed XML ..." on failure.
void parse_xml(const std::string& text, const std::string& what, tinyxml2::XMLDocument* doc);

// "line 12, <joint> 'left_knee_joint'" (the name part only if the element has one).
std::string describe(const tinyxml2::XMLElement* e);

// Throws sh::Error(file, describe(e) + ": " + problem).
[[noreturn]] void fail(const std::filesystem::path& file, const tinyxml2::XMLElement* e,
                       const std::string& problem);

// Whitespace-separated finite numbers; `n` > 0 requires exactly n of them. `attr` names the
// attribute in errors.
std::vector<double> parse_numbers(const std::filesystem::path& file,
                                  const tinyxml2::XMLElement* e, const char* attr,
                                  const char* text, int n);
Eigen::Vector3d parse_vec3(const std::filesystem::path& file, const tinyxml2::XMLElement* e,
                           const char* attr, const char* text);

Quat to_quat(const Eigen::Quaterniond& q);               // normalised, (w, x, y, z)
Eigen::Quaterniond to_eigen(const Quat& q);
Eigen::Matrix3d quat_matrix(const Quat& q);
// URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
Quat rpy_quat(const Eigen::Vector3d& rpy);

// Sets model->isaaclab_index if the joints are exactly the G1's 29 (any order).
void assign_g1_map(RobotModel* model);

}  // namespace sh::robot::detail
