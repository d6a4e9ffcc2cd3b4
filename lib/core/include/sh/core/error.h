// Errors that name the input they are about.
//
// Every reader in the toolkit reports bad input as sh::Error, whose message is
// "<path>: <problem>", so a tool can print it as is and a test can check both parts.
#pragma once

#include <stdexcept>
#include <string>

namespace sh {

class Error : public std::runtime_error {
 public:
  Error(std::string path, std::string problem);
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string path_;
  std::string problem_;
};

}  // namespace sh
