// Checks the host tools make of their command lines before they do any work,
// so that a mistyped command is a usage error that names what is wrong and
// writes nothing — above all, does not overwrite a file it was to read.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "hmcl/sim/files/output_file.hpp"

namespace hmcl::sim {

// Why `value`, given after `option`, is no value: it is another option
// (`--csv --quiet` would otherwise write a file named "--quiet").
inline std::optional<std::string> option_value_problem(const std::string& option, const std::string& value) {
  if (value.empty() || value[0] != '-') return std::nullopt;
  return option + " needs a value, got the option '" + value + "' (for a file of that name write ./" + value + ")";
}

// Walks a tool's arguments one at a time with the checks every tool makes:
// an option given twice (only those named repeatable add up; a second --csv
// would silently win over the first), an option without its value, a value
// that is another option. `usage_error` reports and exits.
class ArgumentCursor {
 public:
  using UsageError = void (*)(const std::string& message);

  ArgumentCursor(int argc, char** argv, UsageError usage_error, std::set<std::string> repeatable = {})
      : argc_(argc), argv_(argv), usage_error_(usage_error), repeatable_(std::move(repeatable)) {}

  // Moves to the next argument; false after the last.
  bool next() {
    if (++index_ >= argc_) return false;
    arg_ = argv_[index_];
    if (is_option() && !repeatable_.contains(arg_) && !given_.insert(arg_).second) fail(arg_ + " is given twice");
    return true;
  }
  const std::string& arg() const { return arg_; }
  bool is_option() const { return !arg_.empty() && arg_[0] == '-'; }

  // The value after the current option. A number's own check names the
  // option, so with `number` a value like "-3" is taken, not refused.
  std::string value(bool number = false) {
    if (index_ + 1 >= argc_) fail(arg_ + " needs a value");
    std::string text = argv_[++index_];
    if (const auto problem = option_value_problem(arg_, text); problem && !number) fail(*problem);
    return text;
  }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    usage_error_(message);
    std::abort();  // usage_error exits; this is never reached
  }

  int argc_;
  char** argv_;
  UsageError usage_error_;
  std::set<std::string> repeatable_;
  std::set<std::string> given_;
  int index_ = 0;
  std::string arg_;
};

// A file a tool reads or writes: the option that names it, and every name
// it may use on disk (an OutputFile: the path, its .tmp and its .partial).
struct FileUse {
  std::string option;
  std::vector<std::string> paths;
};

inline std::vector<std::string> output_file_names(const std::string& path) {
  return {path, path + ".tmp", path + ".partial"};
}

// Whether two names lead to one file: the same path once links (even one
// whose file is yet to be written) and ".." are resolved, or two hard links
// to one file.
inline bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::equivalent(a, b, ec)) return true;
  const auto canonical_a = std::filesystem::weakly_canonical(output_destination(a).path, ec);
  if (ec) return a == b;
  const auto canonical_b = std::filesystem::weakly_canonical(output_destination(b).path, ec);
  if (ec) return a == b;
  return canonical_a == canonical_b;
}

// The first two uses that would touch one file ("--csv 'run.log' and the
// log 'run.log' are one file"), or nothing if every file is distinct.
inline std::optional<std::string> shared_file_problem(const std::vector<FileUse>& uses) {
  const auto named = [](const FileUse& use, const std::string& name) {
    return use.option + " '" + use.paths.front() + "'" + (name == use.paths.front() ? "" : " (as '" + name + "')");
  };
  for (std::size_t i = 0; i < uses.size(); ++i) {
    for (std::size_t j = i + 1; j < uses.size(); ++j) {
      for (const auto& a : uses[i].paths) {
        for (const auto& b : uses[j].paths) {
          if (same_file(a, b)) return named(uses[j], b) + " and " + named(uses[i], a) + " are one file";
        }
      }
    }
  }
  return std::nullopt;
}

}  // namespace hmcl::sim
