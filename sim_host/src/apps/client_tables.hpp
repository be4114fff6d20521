// hmcl-export-config --tables: every table a client of the board needs
// besides the configuration's fields (--schema), as JSON, read from the
// code's own tables: the protections and their channels, the relations
// between configuration fields, the blob errors, the commands and their
// results, the status and fault-code bits. tools/config_schema.py writes
// them into docs/safety.md and docs/formats.md, and its --check (a ctest)
// fails when the docs and the code differ.
#pragma once

namespace hmcl::sim {

void print_client_tables();

}  // namespace hmcl::sim
