// The controller's configuration as bytes: the field table and what is
// derived from it (fields, visit_fields, validate), the blob (blob.hpp) and
// the two flash slots (config_slots.hpp). Include the piece you need; this
// header includes them all.
#pragma once

#include "hmcl/config/blob.hpp"
#include "hmcl/config/config_slots.hpp"
