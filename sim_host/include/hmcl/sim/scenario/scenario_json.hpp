// Scenario documents as JSON: parsed strictly (a key twice, a number beyond
// a double, nesting too deep are ConfigErrors naming the key), checked against
// the defaults file as schema, merged, and overridden by --set key=value.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hmcl::sim::scenario_json {

using nlohmann::json;

// json::parse, refusing what it would take silently or abort on; bad syntax
// stays a json::parse_error. `prefix`: where the text sits, for messages.
json parse_strict(const std::string& text, const std::string& prefix);
// A whole file (`what` names it in messages), parsed strictly.
json read_json_file(const std::string& path, const std::string& what);
// The same for a file's contents already read; `path` names it in messages.
json parse_json_file_text(const std::string& text, const std::string& path, const std::string& what);
// What a json::exception says, without its "[json.exception.type_error.316] ".
std::string json_error_detail(const json::exception& e);
// "a number", "an array", … for messages.
const char* kind_name(const json& v);
// Every key of `doc` must exist in `schema` with the same kind of value.
void check_against_schema(const json& doc, const json& schema, const std::string& prefix);
void deep_merge(json& base, const json& overlay);
std::vector<std::string> split_path(const std::string& path);
// Applies one "key.path=value" to `doc` (a bare word is a string).
void apply_override(json& doc, const json& schema, const std::string& assignment);

}  // namespace hmcl::sim::scenario_json
