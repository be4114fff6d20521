#include "client_tables.hpp"

#include <cstdint>
#include <iostream>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "firmware/lockout_fault_codes.hpp"
#include "hmcl/bench_layout.hpp"
#include "hmcl/config/blob_error.hpp"
#include "hmcl/config/relations.hpp"
#include "hmcl/control/command.hpp"
#include "hmcl/control/run_status.hpp"
#include "hmcl/safety/protections.hpp"
#include "hmcl/safety/supervisor.hpp"

namespace hmcl::sim {

namespace {

using Json = nlohmann::ordered_json;

// A one-byte code is listed when the code gives it a meaning: meaning()'s
// switch covers every enumerator (-Wswitch), so a new one cannot be missed.
template <class Code>
Json code_table() {
  Json rows = Json::array();
  for (unsigned code = 0; code <= 0xFF; ++code) {
    const auto value = static_cast<Code>(code);
    const char* meaning = nullptr;
    if constexpr (std::is_same_v<Code, config::BlobError>) {
      meaning = config::meaning(value);
    } else {
      meaning = control::meaning(value);
    }
    if (meaning == nullptr) continue;
    rows.push_back({{"code", code}, {"name", to_string(value)}, {"meaning", meaning}});
  }
  return rows;
}

Json protections() {
  Json rows = Json::array();
  for (std::size_t i = 0; i < safety::kProtectionCount; ++i) {
    const safety::ProtectionSpec& spec = safety::kProtections[i];
    const safety::ProtectionDoc& doc = safety::kProtectionDocs[i];
    Json channels = Json::array();
    for (int channel = 0; channel < layout::kPressureChannelCount; ++channel) {
      if ((spec.channels >> channel) & 1u) channels.push_back(channel);
    }
    const config::BlobError blind = config::blinds(spec.id);
    rows.push_back({{"name", doc.name},
                    {"channels", channels},
                    {"latches", doc.latches},
                    {"doc", doc.doc},
                    {"blind_error", {{"code", static_cast<unsigned>(blind)}, {"name", to_string(blind)}}}});
  }
  return rows;
}

Json relations() {
  Json rows = Json::array();
  for (const config::RelationSpec& r : config::kRelations) {
    rows.push_back({{"field_number", static_cast<unsigned>(r.field)}, {"field", to_string(r.field)}, {"rule", r.rule}});
  }
  return rows;
}

// One row per bit of a 16-bit word; `name` null for a bit not defined.
template <class Name>
Json bit_table(Name name_of) {
  Json rows = Json::array();
  for (unsigned bit = 0; bit < 16; ++bit) {
    const char* name = name_of(bit);
    rows.push_back({{"bit", bit}, {"mask", 1u << bit}, {"name", name ? Json(name) : Json(nullptr)}});
  }
  return rows;
}

}  // namespace

void print_client_tables() {
  Json channels = Json::array();
  for (const char* name : layout::kPressureChannelNames) channels.push_back(name);
  Json tables;
  tables["channels"] = channels;
  tables["protections"] = protections();
  tables["relations"] = relations();
  tables["blob_errors"] = code_table<config::BlobError>();
  tables["commands"] = code_table<control::CommandCode>();
  tables["command_results"] = code_table<control::CommandResult>();
  tables["status_bits"] = bit_table([](unsigned bit) { return control::status_bits::name(bit); });
  tables["supervisor_fault_bits"] = safety::faults::kCount;
  tables["fault_bits"] = bit_table([](unsigned bit) {
    const char* supervisor = safety::faults::name(bit);
    return supervisor != nullptr ? supervisor : firmware::lockout_fault_name(bit);
  });
  std::cout << tables.dump(1) << "\n";
}

}  // namespace hmcl::sim
