// The serial protocol, version 2 (docs/formats.md, "Serial protocol"): one
// include for all of it.
//
//   message_type.hpp  protocol version, delimiter, the type byte of each message
//   field_codes.hpp   codes carried in payloads (commands, status bits, results)
//   frame_types.hpp   the messages and their fields
//   frame_list.hpp    the one list of messages, and what is folded over it
//   frame_sizes.hpp   header, CRC and largest-frame sizes
//   message.hpp       a decoded message of any type
//   frame_codec.hpp   encode, decode and their errors
#pragma once

#include "hmcl/telemetry/field_codes.hpp"
#include "hmcl/telemetry/frame_codec.hpp"
#include "hmcl/telemetry/frame_list.hpp"
#include "hmcl/telemetry/frame_sizes.hpp"
#include "hmcl/telemetry/frame_types.hpp"
#include "hmcl/telemetry/message.hpp"
#include "hmcl/telemetry/message_type.hpp"
