// The plot of a run (hmcl-sim --plot): tools/plot_run.py run on the run's
// CSV, without a shell, by the Python that has matplotlib.
#include "hmcl/sim/run/plot.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <vector>

#ifndef HMCL_TOOLS_DIR
#error "HMCL_TOOLS_DIR must name the folder of tools/plot_run.py"
#endif

extern char** environ;

namespace hmcl::sim {
namespace {

// Debian's python3-matplotlib lives with /usr/bin/python3, which another
// python3 earlier on PATH (pyenv, venv) may not see; HMCL_PYTHON names
// another (one program: it is not split into words).
std::string python_interpreter() {
  if (const char* env = std::getenv("HMCL_PYTHON"); env && *env) return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

// Runs a program and waits for it: no shell, so a scenario name or a path is
// one argument whatever characters it holds. Its exit status; -1 if it could
// not be started or did not exit.
int run_program(const std::vector<std::string>& command) {
  std::vector<char*> argv;
  for (const auto& word : command) argv.push_back(const_cast<char*>(word.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

std::optional<std::string> make_plot(const PlotRequest& request) {
  std::vector<std::string> command{python_interpreter(), HMCL_TOOLS_DIR "/plot_run.py", "--csv=" + request.csv,
                                   "--out=" + request.out, "--title=" + request.title};
  if (request.quiet) command.push_back("--quiet");
  if (request.summary) command.push_back("--summary=" + *request.summary);
  if (request.targets) command.push_back("--targets=" + *request.targets);
  if (run_program(command) == 0) return std::nullopt;
  std::string shown;
  for (const auto& word : command) shown += (shown.empty() ? "" : " ") + word;
  return shown;
}

}  // namespace hmcl::sim
