// Every scalar of a configuration, in wire order, from the field table:
// `visit(field, index, value...)` is called once per element, with the
// element of each configuration given (one to read or write a configuration,
// two to copy or compare between them, e.g. ControlConfig<double> to
// ControlConfig<float>). A value is a float (or T), std::uint8_t,
// std::uint16_t, int (the valve characteristic's point counts) or an enum.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmcl/config/fields.hpp"

namespace hmcl::config {

template <class Visitor, class... Configs>
[[gnu::cold]] constexpr void visit_fields(Visitor&& visit, Configs&... configs) {
  // `access` names `c` and `i`; it is evaluated on each configuration.
#define HMCL_VISIT_ELEMENT(id, since, path, count, access, ...) \
  visit(Field::id, static_cast<std::uint8_t>(i), [&](auto& c) -> decltype(auto) { return (access); }(configs)...);
#define HMCL_VISIT_FIELD(id, since, path, count, access, ...)            \
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) { \
    HMCL_VISIT_ELEMENT(id, since, path, count, access)                    \
  }
#define HMCL_VISIT_RECORD(count, LIST)                               \
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) { \
    LIST(HMCL_VISIT_ELEMENT)                                         \
  }
  HMCL_CONFIG_FIELDS(HMCL_VISIT_FIELD, HMCL_VISIT_RECORD)
#undef HMCL_VISIT_RECORD
#undef HMCL_VISIT_FIELD
#undef HMCL_VISIT_ELEMENT
}

}  // namespace hmcl::config
