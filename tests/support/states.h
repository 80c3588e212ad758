// A relational state from proposition names, interned into `symbols`: how
// the hand-built machines and traces of the tests are written.
#pragma once

#include <initializer_list>
#include <vector>

#include "core/qual/state.h"
#include "core/qual/symbol_table.h"

namespace verbd::testing {

inline State state_of(SymbolTable& symbols, std::initializer_list<const char*> names) {
  std::vector<PropId> ids;
  for (const char* n : names) ids.push_back(symbols.intern(n));
  return State(ids);
}

}  // namespace verbd::testing
