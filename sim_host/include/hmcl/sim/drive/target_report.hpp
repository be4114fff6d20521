// A lockstep run's report (LockstepReport) in the summary and on stdout.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "hmcl/sim/drive/lockstep_drive.hpp"
#include "hmcl/sim/drive/target_link.hpp"

namespace hmcl::sim {

// The summary's "target" object; `kind` as --target gave it.
nlohmann::json target_json(const std::string& kind, const LockstepReport& report);
// Its lines under the summary; `target` as --target gave it.
void print_target_report(const std::string& target, TargetSpec::Kind kind, const LockstepReport& report);

}  // namespace hmcl::sim
