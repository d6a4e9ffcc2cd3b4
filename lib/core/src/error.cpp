#include "sh/core/error.h"

#include <utility>

namespace sh {

Error::Error(std::string path, std::string problem)
    : std::runtime_error(path.empty() ? problem : path + ": " + problem),
      path_(std::move(path)),
      problem_(std::move(problem)) {}

}  // namespace sh
