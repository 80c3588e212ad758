#include "storage/relational_trace.h"

#include <nlohmann/json.hpp>

#include <algorithm>

#include "core/qual/fluent.h"

namespace verbd::storage {

std::string relational_to_json(const RelationalTrace& trace) {
  nlohmann::json fl = nlohmann::json::array();
  for (const auto& f : trace.fluents) fl.push_back(nlohmann::json::array({f.prop, f.start, f.end}));
  return nlohmann::json{{"length", trace.length}, {"fluents", std::move(fl)}}.dump();
}

Result<RelationalTrace> relational_from_json(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("length") || !j.contains("fluents") ||
      !j["length"].is_number_integer() || !j["fluents"].is_array()) {
    return Error{"stored relational trace is not {length, fluents}", "relational"};
  }
  RelationalTrace t;
  t.length = j["length"].get<std::int32_t>();
  t.fluents.reserve(j["fluents"].size());
  for (const auto& f : j["fluents"]) {
    if (!f.is_array() || f.size() != 3 || !f[0].is_string() || !f[1].is_number_integer() ||
        !f[2].is_number_integer()) {
      return Error{"stored fluent is not [prop, start, end]", "relational.fluents"};
    }
    t.fluents.push_back({f[0].get<std::string>(), f[1].get<std::int32_t>(), f[2].get<std::int32_t>()});
  }
  return t;
}

RelationalTrace lift(const RelationalTrace& trace, const RoleBinding& binding) {
  if (binding.empty()) return trace;
  RelationalTrace out;
  out.length = trace.length;
  out.fluents.reserve(trace.fluents.size());
  for (const auto& f : trace.fluents) out.fluents.push_back({lift_proposition(f.prop, binding), f.start, f.end});
  return out;
}

std::vector<TokenKey> sequence_of(const RelationalTrace& trace, SymbolTable& symbols,
                                  const SequenceOptions& options) {
  std::vector<Fluent> fluents;
  fluents.reserve(trace.fluents.size());
  for (const auto& f : trace.fluents) fluents.push_back({symbols.intern(f.prop), f.start, f.end});
  return make_sequence(fluents, symbols, options).tokens;
}

SignatureOptions default_signature_options() { return SignatureOptions{}; }

Signature train_signature(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols) {
  Signature sig(default_signature_options());
  for (const auto& t : lifted) sig.update(sequence_of(t, symbols));
  return sig;
}

RelationalTrace relational_of(const Pmts& pmts, const SymbolTable& symbols) {
  const Pmts collapsed = collapse(pmts);
  RelationalTrace out;
  out.length = static_cast<std::int32_t>(collapsed.size());
  for (const auto& f : fluents_from_pmts(collapsed)) out.fluents.push_back({symbols.name(f.prop), f.start, f.end});
  return out;
}

Pmts pmts_of(const RelationalTrace& trace, SymbolTable& symbols) {
  std::vector<std::vector<PropId>> steps(static_cast<std::size_t>(std::max(trace.length, 0)));
  for (const auto& f : trace.fluents) {
    const PropId id = symbols.intern(f.prop);
    for (std::int32_t t = std::max(f.start, 0); t < f.end && t < trace.length; ++t) {
      steps[static_cast<std::size_t>(t)].push_back(id);
    }
  }
  Pmts out;
  out.reserve(steps.size());
  for (auto& s : steps) out.emplace_back(std::move(s));
  return out;
}

nlohmann::json train_vfsm_body(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols, bool negative) {
  std::vector<FluentTrace> traces;
  std::vector<Pmts> collapsed;
  for (const auto& t : lifted) {
    collapsed.push_back(collapse(pmts_of(t, symbols)));
    traces.push_back({fluents_from_pmts(collapsed.back()), static_cast<std::int32_t>(collapsed.back().size())});
  }
  SignatureVfsmOptions o;
  o.fraction = kVfsmFraction;
  o.generalize = !negative;  // a negative machine stays as specific as its violations
  SignatureVfsm learned = traces.empty() ? SignatureVfsm{} : learn_signature_vfsm(traces, symbols, o);
  // What the demonstrations did at each stage, for the planner (as
  // learn_vfsm does for the CLI's sig models).
  learned.machine = learned.machine.with_stage_stats(collapsed).with_contact_orders(collapsed, symbols);
  return {{"learner", "sig"},
          {"fraction", kVfsmFraction},
          {"fraction_used", traces.empty() ? 0.0 : learned.fraction_used},
          {"note", learned.note},
          {"traces", traces.size()},
          {"machine", learned.machine.to_json(symbols)}};
}

}  // namespace verbd::storage
