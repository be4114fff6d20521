// The error a run stops with: the plant could not be integrated, a file could
// not be written, the target on the link failed (LinkError, target_link.hpp).
// Below the run so that the drives and their links can throw it too.
#pragma once

#include <stdexcept>

namespace hmcl::sim {

class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hmcl::sim
