// Labelled 3-D marker trajectories: what the C3D and Motive CSV readers give and what the
// mocap cleaning and fitting take. Positions are in metres in the file's own (lab) frame; the
// unit the file declared and its up axis are kept so a caller can say where numbers came from.
// A missing sample (occluded, residual < 0, an empty CSV cell) is NaN in all three coordinates.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sh/motion/types.h"

namespace sh::io {

struct MarkerTrajectories {
  std::vector<std::string> labels;        // M names, e.g. "LWristOut" ("Subject:" prefix kept)
  std::vector<std::string> descriptions;  // M, empty strings where the file has none
  double rate_hz = 0.0;                   // frames per second
  int first_frame = 1;                    // the file's number of frame 0 (C3D is 1-based)
  std::string source_units;               // "mm", "m", "cm" as declared; positions are metres
  char up_axis = 'z';                     // 'y' or 'z': the lab's vertical axis as far as known
  // T x 3M: frame t, marker m at columns 3m..3m+2. NaN = gap.
  motion::RowMatrixXd positions;

  int num_frames() const { return static_cast<int>(positions.rows()); }
  int num_markers() const { return static_cast<int>(labels.size()); }
  bool valid(int t, int m) const { return !std::isnan(positions(t, 3 * m)); }
  Eigen::Vector3d at(int t, int m) const {
    return Eigen::Vector3d(positions(t, 3 * m), positions(t, 3 * m + 1), positions(t, 3 * m + 2));
  }
  void set(int t, int m, const Eigen::Vector3d& p) {
    for (int c = 0; c < 3; ++c) positions(t, 3 * m + c) = p(c);
  }
  void clear(int t, int m) {
    for (int c = 0; c < 3; ++c) positions(t, 3 * m + c) = std::nan("");
  }
  // Index of a label, matching either the whole label or the part after "Subject:"; -1 if none.
  int find(const std::string& label) const;
};

// Frames [begin, begin + count) of a capture with all its labels and metadata, copying only
// those rows (count 0: the metadata alone, for a caller that fills positions itself).
// std::out_of_range when the range is not inside the capture.
MarkerTrajectories frames_of(const MarkerTrajectories& markers, int begin, int count);

}  // namespace sh::io
