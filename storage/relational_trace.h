// RelationalTrace: a demonstration in the form every learner reads — named
// fluents over `length` steps, with object names as uploaded (not lifted).
// Whatever format a trace arrives in (states, fluents, object tracks),
// the API decodes it to this form before it reaches the store.
//
// Also the learning steps the store runs inside its transactions: lifting a
// trace by its binding and turning it into a qualitative sequence, and
// training a signature from a list of traces. Plain values and pure
// functions; thread-safe given distinct SymbolTables.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/signature.h"
#include "core/learn/vfsm.h"
#include "core/qual/state.h"
#include "core/qual/allen.h"
#include "core/qual/proposition.h"
#include "core/qual/result.h"

namespace verbd::storage {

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

// Compact JSON: {"length":N,"fluents":[["p",start,end],…]}.
std::string relational_to_json(const RelationalTrace& trace);
Result<RelationalTrace> relational_from_json(const std::string& text);

// The same trace with every proposition lifted by the binding.
RelationalTrace lift(const RelationalTrace& trace, const RoleBinding& binding);

// The qualitative sequence of a trace, interning its propositions.
std::vector<TokenKey> sequence_of(const RelationalTrace& trace, SymbolTable& symbols,
                                  const SequenceOptions& options = {});

// The options every stored signature is trained with.
SignatureOptions default_signature_options();

// A signature trained on the (already lifted) traces in order.
Signature train_signature(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols);

// The relational form of a PMTS over `symbols`: consecutive identical
// states collapsed (DESIGN.md §1), then its fluents.
RelationalTrace relational_of(const Pmts& pmts, const SymbolTable& symbols);

// The trace as a PMTS (one state per step), interning its propositions.
Pmts pmts_of(const RelationalTrace& trace, SymbolTable& symbols);

// The Verb FSM stored for a verb: the signature-pruned learner (fraction
// 0.8, lower when pruning leaves nothing) over the lifted traces, each
// collapsed first; the empty machine when there is no trace; `negative`:
// the violations' machine (SignatureVfsmOptions::generalize off). The model
// body is {"learner":"sig","fraction","fraction_used","note","traces",
// "machine": Vfsm::to_json}.
constexpr double kVfsmFraction = 0.8;
nlohmann::json train_vfsm_body(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols,
                               bool negative = false);

}  // namespace verbd::storage
