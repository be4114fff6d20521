// A table of rows indexed by their own `id` enumerator (safety::kProtections,
// config::kRelations): checked at compile time, so that a row inserted out of
// order cannot make an id name another row.
#pragma once

#include <cstddef>

namespace hmcl {

template <class Row, std::size_t N>
constexpr bool ids_are_indices(const Row (&rows)[N]) {
  for (std::size_t i = 0; i < N; ++i) {
    if (static_cast<std::size_t>(rows[i].id) != i) return false;
  }
  return true;
}

}  // namespace hmcl
