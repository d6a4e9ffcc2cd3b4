// OptiTrack Motive CSV exports (format 1.2x): markers, rigid bodies and skeleton bones.
//
// Layout: line 1 holds key,value pairs (Format Version, Capture/Export Frame Rate, Rotation
// Type, Length Units, Coordinate Space, ...); then, after a blank line, the Type, Name and ID
// rows, an optional Parent row, the data-kind row (Rotation / Position / Mean Marker Error /
// Marker Quality), the axis row (Frame, Time (Seconds), X, Y, Z, W, ...) and one row per frame.
// Empty cells are gaps (NaN). Columns are grouped by (type, name, ID): Marker, Rigid Body Marker
// and Bone Marker groups with Position X,Y,Z become markers; Rigid Body and Bone groups become
// rigid bodies. Lengths are converted to metres; Euler angles stay in degrees as written.
// A UTF-8 BOM, CRLF line ends and double-quoted cells are accepted (no line breaks inside quotes).
// Missing Rotation Type means Quaternion, missing Length Units means Meters. Every problem is an
// sh::Error "<path>: line L, column C: ...".
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/io/markers.h"
#include "sh/motion/types.h"

namespace sh::io {

struct MotiveRigidBody {
  std::string name;
  std::string type;  // "Rigid Body" or "Bone"
  // T x 4 (w, x, y, z) for Rotation Type Quaternion (the file's X,Y,Z,W reordered), T x 3
  // Euler angles in degrees (columns X, Y, Z) otherwise; T x 0 when not exported.
  motion::RowMatrixXd rotation;
  motion::RowMatrixXd position;      // T x 3 metres; T x 0 when not exported
  Eigen::VectorXd mean_marker_error;  // T metres (NaN = empty cell); size 0 when not exported
};

struct MotiveCsv {
  std::map<std::string, std::string> metadata;  // line-1 key/value pairs as written
  std::string format_version, rotation_type, length_units, coordinate_space;
  double capture_rate_hz = 0, export_rate_hz = 0;
  Eigen::VectorXd time_s;  // per frame, from the Time (Seconds) column
  // Labels as in the Name row, descriptions = the column type ("Marker", "Rigid Body Marker",
  // "Bone Marker"); rate = export rate (capture rate if absent); first_frame = the first row's
  // frame number; up_axis 'y' (Motive's default).
  MarkerTrajectories markers;
  std::vector<MotiveRigidBody> rigid_bodies;
};

MotiveCsv read_motive_csv(const std::filesystem::path& path);

}  // namespace sh::io
