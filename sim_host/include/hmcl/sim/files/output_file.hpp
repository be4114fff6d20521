// Output files that are whole or say they are not. An OutputFile is written
// to "<path>.tmp" and renamed to <path> by commit(); dropped without commit()
// (the run or replay failed) it keeps what was written as "<path>.partial",
// so nothing recorded is lost and no reader mistakes it for a whole file.
// A symlink at <path> is followed: the temporary file and the rename happen
// next to the file it points to, and the link stays. An existing path that is
// not a regular file (a FIFO, /dev/null, a terminal) is written in place: a
// rename would replace it with a regular file.
#pragma once

#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>

namespace hmcl::sim {

// Where an output's bytes end up.
struct OutputDestination {
  std::string path;       // the path given, or the file a symlink there points to; absolute
  bool in_place = false;  // an existing FIFO or device: written directly, never renamed over
};

inline OutputDestination output_destination(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path p = path;
  std::error_code ec;
  // By hand rather than weakly_canonical: that leaves a dangling link's last
  // part unresolved, and the rename would replace the link. A loop stops at
  // the 40th hop, as the kernel does; opening the path then fails.
  for (int hop = 0; hop < 40 && fs::is_symlink(fs::symlink_status(p, ec)); ++hop) {
    const fs::path target = fs::read_symlink(p, ec);
    if (ec) break;
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
  const fs::file_status status = fs::status(p, ec);
  const fs::path absolute = fs::absolute(p, ec);
  return {(ec ? p : absolute).string(),
          fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status)};
}

class OutputFile {
 public:
  // No path: no file (get() is null, commit() does nothing). A path that
  // cannot be created: failed(), for the caller to report in its own terms.
  explicit OutputFile(const std::optional<std::string>& path) {
    if (!path) return;
    path_ = *path;
    destination_ = output_destination(*path);
    writing_path_ = destination_.in_place ? destination_.path : destination_.path + ".tmp";
    file_ = std::fopen(writing_path_.c_str(), "wb");
    failed_ = file_ == nullptr;
    // A file (not a FIFO or a device, which a reader watches) gets a large
    // buffer: a run's CSV is tens of MB, and stdio's 4 KiB made a write
    // system call every ten rows.
    if (file_ && !destination_.in_place) std::setvbuf(file_, nullptr, _IOFBF, std::size_t{1} << 20);
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile() { abandon(); }

  std::FILE* get() const { return file_; }
  bool failed() const { return failed_; }
  const std::string& path() const { return path_; }
  // Where abandon() leaves what was written.
  std::string partial_path() const {
    return destination_.in_place ? destination_.path : destination_.path + ".partial";
  }

  // Returns false if the data did not all reach the disk (the file is then
  // kept as .partial). True, and nothing done, for no file.
  [[nodiscard]] bool commit() {
    if (!file_) return true;
    const bool flushed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (destination_.in_place) return flushed;
    std::error_code ec;
    std::filesystem::rename(writing_path_, flushed ? destination_.path : partial_path(), ec);
    return flushed && !ec;
  }
  void abandon() {
    if (!file_) return;
    std::fclose(file_);
    file_ = nullptr;
    if (destination_.in_place) return;
    std::error_code ignored;
    std::filesystem::rename(writing_path_, partial_path(), ignored);
  }

 private:
  std::FILE* file_ = nullptr;
  bool failed_ = false;
  std::string path_, writing_path_;
  OutputDestination destination_;
};

// A small file (a summary) written whole, as an OutputFile.
inline void write_file_atomically(const std::string& path, const std::string& text) {
  OutputFile out(path);
  if (out.failed()) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  const bool written = std::fwrite(text.data(), 1, text.size(), out.get()) == text.size();
  if (!written || !out.commit()) throw std::runtime_error("cannot write '" + path + "' (disk full?)");
}

// Why an output path cannot be written, checked before a long run starts:
// empty, a folder, a folder that does not exist or takes no new file, a file
// that may not be written. Empty if it can be tried.
inline std::optional<std::string> output_path_problem(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string named = "'" + path + "'";
  if (path.empty()) return named + ": the path is empty";
  const OutputDestination destination = output_destination(path);
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(destination.path, ec))) return named + ": too many levels of symbolic links";
  if (fs::is_directory(destination.path, ec)) return named + " is a folder";
  if (fs::exists(destination.path, ec) && ::access(destination.path.c_str(), W_OK) != 0) {
    return named + " cannot be written: " + std::strerror(errno);
  }
  if (destination.in_place) return std::nullopt;
  const fs::path parent = fs::path(destination.path).parent_path();
  const fs::path folder = parent.empty() ? fs::path(".") : parent;
  if (!fs::is_directory(folder, ec)) return named + ": folder '" + folder.string() + "' does not exist";
  // The only sure test that the folder takes a new file (permissions, a
  // read-only mount, /proc) is to make one.
  std::string probe = (folder / ".hmcl-probe-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) return named + ": no file can be created in folder '" + folder.string() + "': " + std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return std::nullopt;
}

}  // namespace hmcl::sim
