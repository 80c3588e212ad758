// RelationalTrace: a trace in the form every learner reads — named fluents
// over `length` steps, with object names as uploaded (not lifted). Whatever
// format a trace arrives in (states, fluents, object tracks), it is decoded
// to this form before it is stored or learned from.
//
// And the pure functions between it and the other levels of DESIGN.md §1:
// lifting by a role binding, its qualitative sequence, and the one
// conversion each way between fluents and a PMTS (relational_of, pmts_of).
// Plain values and pure functions; thread-safe given distinct SymbolTables.
// (Its JSON text form is storage's: storage/codecs.h.)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/qual/allen.h"
#include "core/qual/proposition.h"
#include "core/qual/state.h"
#include "core/qual/symbol_table.h"

namespace verbd {

struct NamedFluent {
  std::string prop;
  std::int32_t start = 0;
  std::int32_t end = 0;
  friend bool operator==(const NamedFluent&, const NamedFluent&) = default;
};

struct RelationalTrace {
  std::vector<NamedFluent> fluents;
  std::int32_t length = 0;
  friend bool operator==(const RelationalTrace&, const RelationalTrace&) = default;
};

// The same trace with every proposition lifted by the binding (object names
// replaced by role names); unchanged when the binding is empty.
RelationalTrace lift(const RelationalTrace& trace, const RoleBinding& binding);

// The qualitative sequence of a trace, interning its propositions.
std::vector<TokenKey> sequence_of(const RelationalTrace& trace, SymbolTable& symbols,
                                  const SequenceOptions& options = {});

// The relational form of a PMTS over `symbols`: consecutive identical
// states collapsed (DESIGN.md §1), then its fluents.
RelationalTrace relational_of(const Pmts& pmts, const SymbolTable& symbols);

// The trace as a PMTS (one state per step, not collapsed), interning its
// propositions; each fluent is clipped to [0, length) (states_of).
Pmts pmts_of(const RelationalTrace& trace, SymbolTable& symbols);

}  // namespace verbd
