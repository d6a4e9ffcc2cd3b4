#include "sh/io/markers.h"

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

}  // namespace sh::io
