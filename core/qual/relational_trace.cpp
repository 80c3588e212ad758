#include "core/qual/relational_trace.h"

#include <string_view>
#include <unordered_map>

#include "core/qual/fluent.h"

namespace verbd {

RelationalTrace lift(const RelationalTrace& trace, const RoleBinding& binding) {
  if (binding.empty()) return trace;
  RelationalTrace out;
  out.length = trace.length;
  out.fluents.reserve(trace.fluents.size());
  // A trace repeats each proposition over many fluents: each distinct one is
  // parsed and lifted once.
  std::unordered_map<std::string_view, std::string> lifted;
  for (const auto& f : trace.fluents) {
    auto it = lifted.find(f.prop);
    if (it == lifted.end()) it = lifted.emplace(f.prop, lift_proposition(f.prop, binding)).first;
    out.fluents.push_back({it->second, f.start, f.end});
  }
  return out;
}

std::vector<TokenKey> sequence_of(const RelationalTrace& trace, SymbolTable& symbols,
                                  const SequenceOptions& options) {
  std::vector<Fluent> fluents;
  fluents.reserve(trace.fluents.size());
  for (const auto& f : trace.fluents) fluents.push_back({symbols.intern(f.prop), f.start, f.end});
  return make_sequence(fluents, symbols, options).tokens;
}

RelationalTrace relational_of(const Pmts& pmts, const SymbolTable& symbols) {
  const Pmts collapsed = collapse(pmts);
  RelationalTrace out;
  out.length = static_cast<std::int32_t>(collapsed.size());
  for (const auto& f : fluents_from_pmts(collapsed)) out.fluents.push_back({symbols.name(f.prop), f.start, f.end});
  return out;
}

Pmts pmts_of(const RelationalTrace& trace, SymbolTable& symbols) {
  std::vector<Fluent> fluents;
  fluents.reserve(trace.fluents.size());
  for (const auto& f : trace.fluents) fluents.push_back({symbols.intern(f.prop), f.start, f.end});
  return states_of(fluents, trace.length);
}

}  // namespace verbd
