// hmcl-export-config: writes the controller configuration of a scenario as a
// C++ header holding its configuration blob (config/control_config_blob.hpp),
// for a board to carry as its built-in default.
//   hmcl-export-config [FILE.json] [--scenario NAME] [--set key=value ...]
//                      [--namespace NS] [--name IDENT] [--output PATH]
//   hmcl-export-config --schema | --tables   (--tables: client_tables.hpp)
// --schema prints the configuration's field table (config/field_table.hpp)
// as JSON, from which tools/config_schema.py writes defaults.json's keys and
// the field table of docs/formats.md.
// The scenario is loaded exactly as hmcl-sim loads it (sim::load_scenario);
// the configuration is sim::control_config<float>(scenario), the one the
// host run of the float core uses. Without --output the header goes to stdout.
// Exit codes: 0 written, 2 bad input (names the option, key or file; an
// output path that cannot be written, an open-loop drive), 3 the
// configuration is not a valid blob (names the field), 4 cannot write.
#include <algorithm>
#include <cmath>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "client_tables.hpp"
#include "command_line.hpp"
#include "hmcl/config/control_config_blob.hpp"
#include "hmcl/sim/scenario/config_export.hpp"
#include "hmcl/sim/scenario/control_config.hpp"
#include "hmcl/sim/scenario/scenario.hpp"
#include "hmcl/units.hpp"

namespace {

constexpr int kExitUsage = 2;
constexpr int kExitInvalidConfig = 3;
constexpr int kExitWrite = 4;

const char* kUsage =
    "usage: hmcl-export-config [FILE.json] [--scenario NAME] [--set key=value ...]\n"
    "                          [--namespace NS] [--name IDENT] [--output PATH]\n"
    "       hmcl-export-config --schema | --tables\n";

struct Options {
  hmcl::sim::ScenarioRequest request;
  std::string name_space = "hmcl::boards::stm32f746g_disco";
  std::string identifier = "kDefaultConfigBlob";
  std::optional<std::string> output;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "hmcl-export-config: error: " << message << "\n" << kUsage;
  std::exit(kExitUsage);
}

// C++20's keywords and alternative tokens: not names a header can declare.
bool is_keyword(std::string_view text) {
  static const std::set<std::string_view> kKeywords{
      "alignas", "alignof", "and", "and_eq", "asm", "auto", "bitand", "bitor", "bool", "break", "case", "catch",
      "char", "char8_t", "char16_t", "char32_t", "class", "compl", "concept", "const", "consteval", "constexpr",
      "constinit", "const_cast", "continue", "co_await", "co_return", "co_yield", "decltype", "default", "delete",
      "do", "double", "dynamic_cast", "else", "enum", "explicit", "export", "extern", "false", "float", "for",
      "friend", "goto", "if", "inline", "int", "long", "mutable", "namespace", "new", "noexcept", "not", "not_eq",
      "nullptr", "operator", "or", "or_eq", "private", "protected", "public", "register", "reinterpret_cast",
      "requires", "return", "short", "signed", "sizeof", "static", "static_assert", "static_cast", "struct",
      "switch", "template", "this", "thread_local", "throw", "true", "try", "typedef", "typeid", "typename",
      "union", "unsigned", "using", "virtual", "void", "volatile", "wchar_t", "while", "xor", "xor_eq"};
  return kKeywords.contains(text);
}

bool is_identifier(const std::string& text) {
  if (text.empty() || std::isdigit(static_cast<unsigned char>(text[0])) || is_keyword(text)) return false;
  for (const char c : text) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

bool is_namespace(const std::string& text) {
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find("::", start);
    if (!is_identifier(text.substr(start, end == std::string::npos ? std::string::npos : end - start))) return false;
    if (end == std::string::npos) return true;
    start = end + 2;
  }
}

// The output must be writable, and neither it nor its .tmp the scenario
// file, before anything is written.
void check_output(const Options& o) {
  if (!o.output) return;
  if (const auto problem = hmcl::sim::output_path_problem(*o.output)) usage_error("--output " + *problem);
  if (!o.request.file) return;
  if (const auto problem = hmcl::sim::shared_file_problem(
          {{"the scenario file", {*o.request.file}}, {"--output", hmcl::sim::output_file_names(*o.output)}})) {
    usage_error(*problem);
  }
}

Options parse(int argc, char** argv) {
  Options o;
  hmcl::sim::ArgumentCursor args(argc, argv, usage_error, {"--set"});
  while (args.next()) {
    const std::string& arg = args.arg();
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(std::fflush(stdout) == 0 ? 0 : kExitWrite);
    } else if (arg == "--schema") {
      std::cout << hmcl::sim::config_schema().dump(1) << "\n";
      std::exit(0);
    } else if (arg == "--tables") {  // the other tables of the docs (client_tables.hpp)
      hmcl::sim::print_client_tables();
      std::exit(0);
    } else if (arg == "--scenario") {
      o.request.name = args.value();
    } else if (arg == "--set") {
      o.request.overrides.push_back(args.value());
    } else if (arg == "--namespace") {
      o.name_space = args.value();
      if (!is_namespace(o.name_space)) {
        usage_error("--namespace '" + o.name_space + "' is not a C++ namespace name (identifiers, not keywords, "
                    "joined by ::)");
      }
    } else if (arg == "--name") {
      o.identifier = args.value();
      if (!is_identifier(o.identifier)) {
        usage_error("--name '" + o.identifier + "' is not a C++ identifier (letters, digits and _, not first a "
                    "digit, not a keyword)");
      }
    } else if (arg == "--output") {
      o.output = args.value();
    } else if (args.is_option()) {
      usage_error("unknown option '" + arg + "'");
    } else if (o.request.file) {
      usage_error("more than one scenario file given ('" + *o.request.file + "', '" + arg + "')");
    } else {
      o.request.file = arg;
    }
  }
  if (!o.request.file && !o.request.name) usage_error("give a scenario file or --scenario NAME");
  check_output(o);
  return o;
}

// The command that regenerates the header, without --output (so the text
// does not depend on where it is written).
std::string generating_command(const Options& o) {
  std::string command = "hmcl-export-config";
  if (o.request.file) command += " " + *o.request.file;
  if (o.request.name) command += " --scenario " + *o.request.name;
  for (const auto& set : o.request.overrides) command += " --set " + set;
  command += " --namespace " + o.name_space + " --name " + o.identifier;
  return command;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  hmcl::sim::Scenario scenario;
  try {
    scenario = hmcl::sim::load_scenario(options.request);
  } catch (const hmcl::sim::ConfigError& e) {
    std::cerr << "hmcl-export-config: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {  // the reader should have said which key: at least say which scenario
    std::cerr << "hmcl-export-config: error: scenario '" << options.request.file.value_or(options.request.name.value_or("pv"))
              << "' cannot be read: " << e.what() << "\n";
    return kExitUsage;
  }
  // The firmware runs the core's closed loop and nothing else: an open-loop
  // schedule has no configuration a board could carry.
  if (scenario.drive != hmcl::sim::DriveKind::closed_loop) {
    std::cerr << "hmcl-export-config: error: key 'drive' is open_loop: a board runs the closed-loop controller "
                 "only, so there is no firmware configuration of an open-loop drive\n";
    return kExitUsage;
  }

  const auto config = hmcl::sim::control_config<float>(scenario);
  std::array<std::uint8_t, hmcl::config::kBlobSize> blob{};
  const auto encoded = hmcl::config::encode(config, blob);
  if (!encoded.ok()) {
    std::array<char, 128> text{};
    hmcl::config::describe(encoded.error, text);
    std::cerr << "hmcl-export-config: error: the configuration of scenario '" << hmcl::sim::comment_text(scenario.name)
              << "' is not a valid blob: " << text.data() << "\n";
    return kExitInvalidConfig;
  }
  const std::string text = hmcl::sim::config_header_text(
      {options.name_space, options.identifier, generating_command(options)}, scenario, config, blob, encoded.crc);

  if (!options.output) {
    std::fputs(text.c_str(), stdout);
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      std::cerr << "hmcl-export-config: error: cannot write the header to standard output\n";
      return kExitWrite;
    }
    return 0;
  }
  try {
    hmcl::sim::write_file_atomically(*options.output, text);
  } catch (const std::runtime_error& e) {
    std::cerr << "hmcl-export-config: error: " << e.what() << "\n";
    return kExitWrite;
  }
  return 0;
}
