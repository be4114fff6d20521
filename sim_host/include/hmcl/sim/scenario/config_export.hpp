// What hmcl-export-config writes: the configuration's field table
// (config/field_table.hpp) as JSON, from which tools/config_schema.py writes
// defaults.json's keys and docs/formats.md's field table; and a scenario's
// configuration blob as a C++ header, a board's built-in default.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "hmcl/config/blob.hpp"
#include "hmcl/sim/scenario/scenario.hpp"

namespace hmcl::sim {

// The field table, one object per field, in wire order, with its byte offset
// in the blob of the newest format version.
nlohmann::ordered_json config_schema();

// Text from the command line or a scenario file as it may stand in a line
// comment: each control character becomes '?'.
std::string comment_text(std::string text);

struct ConfigHeaderNames {
  std::string name_space;  // of the header's declarations
  std::string identifier;  // the blob's array; its CRC is <identifier>Crc
  std::string command;     // that regenerates the header, for its opening comment
};
// The header holding `blob` (the encoding of `c`, with `crc`), of `scenario`.
std::string config_header_text(const ConfigHeaderNames& names, const Scenario& scenario, const config::Config& c,
                               std::span<const std::uint8_t> blob, std::uint16_t crc);

}  // namespace hmcl::sim
