// Running the host tools as a user does, from the tests.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace hmcl::test {

struct CommandResult {
  int exit_code;       // -1 if the program did not exit normally
  std::string output;  // stdout and stderr
};

// Runs a shell command: its exit code and what it printed.
inline CommandResult run_shell(const std::string& command) {
  CommandResult r{-1, {}};
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string tool_path(const std::string& program) { return std::string(HMCL_BINARY_DIR) + "/sim_host/" + program; }

// Runs build/host/sim_host/<program> with `args` (shell words).
inline CommandResult run_tool(const std::string& program, const std::string& args) {
  return run_shell(tool_path(program) + " " + args + " 2>&1");
}

// The same with the program's standard output on /dev/full, where every
// write fails: `output` is what it said on stderr.
inline CommandResult run_tool_with_full_stdout(const std::string& program, const std::string& args) {
  return run_shell(tool_path(program) + " " + args + " 2>&1 >/dev/full");
}

// A private folder for a test's files, removed with them; outputs are named
// out… so that a test can check none was left behind.
class ScratchDir {
 public:
  ScratchDir() : path_(std::filesystem::temp_directory_path() / ("hmcl-cli-" + std::to_string(::getpid()) + "-" +
                                                    std::to_string(counter_++))) {
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }
  bool empty_of_outputs() const {
    for (const auto& e : std::filesystem::directory_iterator(path_)) {
      const auto n = e.path().filename().string();
      if (n.rfind("out", 0) == 0) return false;
    }
    return true;
  }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

}  // namespace hmcl::test
