// Scenario documents as JSON (scenario_json.hpp): the strict parser, the
// schema check against the defaults, the merge and --set key=value.
#include "hmcl/sim/scenario/scenario_json.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <span>
#include <sstream>

#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim::scenario_json {
namespace {

// Deeper than any key of the schema (defaults.json nests 5 levels), far
// below what the recursive copy, merge and dump of nlohmann::json take
// before the stack overflows (10⁶ levels inside `events` did).
constexpr std::size_t kMaxNesting = 64;

// Where the parser is (e.g. "events[1].t_s"), a key given twice in one
// object (nlohmann::json keeps the last silently, which would hide a typo),
// and nesting beyond kMaxNesting, refused before it is built.
class KeyTracker {
 public:
  explicit KeyTracker(std::string prefix) : prefix_(std::move(prefix)) {}

  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    using Event = json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (levels_.size() == kMaxNesting) {
          const std::string key = nesting_key();
          throw ConfigError(key, (key.empty() ? std::string("the JSON") : "key '" + key + "'") +
                                     " nests arrays or objects more than " + std::to_string(kMaxNesting) +
                                     " levels deep");
        }
        levels_.push_back({event == Event::object_start});
        break;
      case Event::key: {
        Level& level = levels_.back();
        level.key = parsed.get<std::string>();
        if (!level.keys.insert(level.key).second) throw ConfigError(path(), "key '" + path() + "' is given twice");
        break;
      }
      case Event::object_end:
      case Event::array_end:
        levels_.pop_back();
        next_element();
        break;
      case Event::value: next_element(); break;
    }
    return true;
  }

  // The key whose value is being read.
  std::string path() const { return path(levels_.size()); }

 private:
  // The key of the outermost `depth` levels.
  std::string path(std::size_t depth) const {
    std::string p = prefix_;
    for (const Level& level : std::span(levels_).first(depth)) {
      if (!level.object) {
        // (appended piece by piece: "[" + … + "]" trips GCC 12's false -Wrestrict here)
        p += '[';
        p += std::to_string(level.index);
        p += ']';
      } else if (!level.key.empty()) {
        p += (p.empty() ? "" : ".") + level.key;
      }
    }
    return p;
  }

  // The key whose value nests too deep: the path without the run of array
  // indices it ends in ("events", not "events[0][0][0]…").
  std::string nesting_key() const {
    std::size_t depth = levels_.size();
    while (depth > 0 && !levels_[depth - 1].object) --depth;
    return path(depth);
  }

  struct Level {
    bool object;
    std::set<std::string> keys = {};
    std::string key = {};
    std::size_t index = 0;
  };
  void next_element() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
  }
  std::string prefix_;
  std::vector<Level> levels_;
};


bool same_kind(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) return true;
  return a.type() == b.type();
}

}  // namespace

std::string json_error_detail(const json::exception& e) {
  const std::string what = e.what();
  return what.substr(what.find("] ") + 2);
}

// json::parse, refusing what it would take silently or abort on: a key twice
// in one object, a number beyond a double, nesting beyond kMaxNesting. Those
// are ConfigErrors naming the key (`prefix`: where the text sits); bad
// syntax stays a json::parse_error.
json parse_strict(const std::string& text, const std::string& prefix) {
  KeyTracker tracker(prefix);
  try {
    return json::parse(text, [&tracker](int depth, json::parse_event_t event, json& parsed) {
      return tracker(depth, event, parsed);
    });
  } catch (const json::out_of_range& e) {  // 406: "number overflow parsing '1e400'"
    const std::string key = tracker.path();
    throw ConfigError(key, "key '" + key + "' holds a number too large for a double (" + json_error_detail(e) + ")");
  }
}

json read_json_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path, what + " '" + path + "' is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError(path, "cannot open " + what + " '" + path + "': " + std::strerror(errno));
  }
  std::string text;
  try {
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::exception& e) {
    throw ConfigError(path, "cannot read " + what + " '" + path + "': " + e.what());
  }
  return parse_json_file_text(text, path, what);
}

json parse_json_file_text(const std::string& text, const std::string& path, const std::string& what) {
  try {
    return parse_strict(text, "");
  } catch (const json::parse_error& e) {
    throw ConfigError(path, what + " '" + path + "' is not valid JSON: " + e.what());
  } catch (const ConfigError& e) {
    throw ConfigError(e.key(), what + " '" + path + "': " + e.what());
  }
}

const char* kind_name(const json& v) {
  if (v.is_number()) return "a number";
  if (v.is_boolean()) return "true or false";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_object()) return "an object";
  return "null";
}


void check_against_schema(const json& doc, const json& schema, const std::string& prefix) {
  for (const auto& [key, value] : doc.items()) {
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (!schema.contains(key)) throw ConfigError(path, "unknown key '" + path + "'");
    const json& expected = schema.at(key);
    if (!same_kind(value, expected)) {
      throw ConfigError(path, "key '" + path + "' must be " + std::string(kind_name(expected)) +
                                  ", got " + kind_name(value));
    }
    if (value.is_object()) check_against_schema(value, expected, path);
    if (value.is_array() && !expected.empty()) {
      for (std::size_t i = 0; i < value.size(); ++i) {
        if (!same_kind(value[i], expected[0])) {
          throw ConfigError(path, "key '" + path + "[" + std::to_string(i) + "]' must be " +
                                      kind_name(expected[0]) + ", got " + kind_name(value[i]));
        }
      }
    }
  }
}

void deep_merge(json& base, const json& overlay) {
  for (const auto& [key, value] : overlay.items()) {
    if (value.is_object() && base.contains(key) && base[key].is_object()) {
      deep_merge(base[key], value);
    } else {
      base[key] = value;
    }
  }
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream in(path);
  std::string part;
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

void apply_override(json& doc, const json& schema, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(assignment, "--set expects key=value, got '" + assignment + "'");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw ConfigError(key, "--set '" + assignment + "': key '" + key +
                               "' is malformed (a dotted path with an empty part)");
  }
  if (text.empty()) throw ConfigError(key, "--set '" + assignment + "': the value for key '" + key + "' is empty");
  json value;
  try {
    value = parse_strict(text, key);
  } catch (const json::parse_error&) {
    value = text;  // a bare word is a string: --set controller=paper
    // The parser takes only UTF-8, but a bare word is the shell's bytes; the
    // summary, which is JSON, could not hold it (dump() throws) after the run.
    try {
      (void)value.dump();
    } catch (const json::type_error& e) {
      throw ConfigError(key, "--set: the value of key '" + key + "' is not valid UTF-8 (" + json_error_detail(e) + ")");
    }
  }
  const json* s = &schema;
  json* d = &doc;
  const auto parts = split_path(key);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!s->is_object() || !s->contains(parts[i])) throw ConfigError(key, "unknown key '" + key + "' in --set");
    s = &s->at(parts[i]);
    if (i + 1 < parts.size()) {
      if (!d->contains(parts[i]) || !(*d)[parts[i]].is_object()) (*d)[parts[i]] = json::object();
      d = &(*d)[parts[i]];
    }
  }
  (*d)[parts.back()] = value;
}

}  // namespace hmcl::sim::scenario_json
