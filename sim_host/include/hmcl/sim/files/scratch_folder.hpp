// A private folder for temporary files (the plot's CSV when --csv is not
// given), removed with whatever is in it when it goes.
#pragma once

#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

namespace hmcl::sim {

// A private folder for the plot's CSV when --csv is not given; removed with
// whatever is in it (a .partial after a failed run) on every way out of main.
class ScratchFolder {
 public:
  ScratchFolder() {
    std::error_code ec;
    const std::filesystem::path temp = std::filesystem::temp_directory_path(ec);
    if (ec) {
      problem_ = "no folder for temporary files ($TMPDIR): " + ec.message();
      return;
    }
    std::string name = (temp / "hmcl-sim-XXXXXX").string();
    if (::mkdtemp(name.data())) {
      path_ = name;
    } else {
      problem_ = "cannot make a folder in '" + temp.string() + "': " + std::strerror(errno);
    }
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ignored;
    if (!path_.empty()) std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }
  // Why there is no folder; empty if there is one.
  const std::string& problem() const { return problem_; }

 private:
  std::string path_, problem_;
};

}  // namespace hmcl::sim
