#include "sh/io/markers.h"

#include <stdexcept>
#include <string>

namespace sh::io {

int MarkerTrajectories::find(const std::string& label) const {
  for (int m = 0; m < num_markers(); ++m) {
    const std::string& l = labels[static_cast<size_t>(m)];
    if (l == label) return m;
    const auto colon = l.rfind(':');
    if (colon != std::string::npos && l.compare(colon + 1, std::string::npos, label) == 0) return m;
  }
  return -1;
}

MarkerTrajectories frames_of(const MarkerTrajectories& markers, int begin, int count) {
  if (begin < 0 || count < 0 || begin + count > markers.num_frames()) {
    throw std::out_of_range("frames_of: frames " + std::to_string(begin) + " + " + std::to_string(count) +
                            " of a capture of " + std::to_string(markers.num_frames()));
  }
  MarkerTrajectories out;
  out.labels = markers.labels;
  out.descriptions = markers.descriptions;
  out.rate_hz = markers.rate_hz;
  out.first_frame = markers.first_frame;
  out.source_units = markers.source_units;
  out.up_axis = markers.up_axis;
  out.positions = markers.positions.middleRows(begin, count);
  return out;
}

}  // namespace sh::io
