// For the targets whose reader takes a path (scenario files, link logs):
// the input written to one scratch file of this process, rewritten per input.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

inline const std::string& write_input_file(const char* name, const std::uint8_t* data, std::size_t size) {
  static const std::string path = [name] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/hmcl-fuzz-" + std::to_string(::getpid()) + "-" + name;
  }();
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) std::abort();  // not the reader's fault: stop the run, loudly
  if (size > 0 && std::fwrite(data, 1, size, file) != size) std::abort();
  std::fclose(file);
  return path;
}
