#include "api/trace_codec.h"

#include <nlohmann/json.hpp>

#include "core/qual/fluent.h"
#include "core/qual/state.h"

namespace verbd::api {

namespace {

using storage::NamedFluent;
using storage::RelationalTrace;

Decoded<RelationalTrace> fail(Problem p) { return {std::nullopt, std::move(p)}; }

std::string type_name(const nlohmann::json& j) { return j.type_name(); }

// {"states": [[prop, …], …]}: one set of true propositions per step.
// Consecutive identical states are collapsed (DESIGN.md §1) when the
// relational form is made.
class StatesFormat final : public TraceFormat {
 public:
  std::string key() const override { return "states"; }
  Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                  const TraceLimits& limits) const override {
    const auto& states = trace["states"];
    const std::string sp = path + ".states";
    if (!states.is_array()) return fail(Problem::invalid("expected an array of states, got " + type_name(states), sp));
    if (states.empty()) return fail(Problem::invalid("the trace has 0 steps; at least 1 is needed", sp));
    if (states.size() > static_cast<std::size_t>(limits.max_steps)) {
      return fail(Problem::invalid("the trace has " + std::to_string(states.size()) + " steps; at most " +
                                       std::to_string(limits.max_steps) + " are accepted", sp));
    }
    SymbolTable symbols;
    Pmts pmts;
    pmts.reserve(states.size());
    for (std::size_t i = 0; i < states.size(); ++i) {
      const auto& s = states[i];
      const std::string ip = sp + "[" + std::to_string(i) + "]";
      if (!s.is_array()) return fail(Problem::invalid("expected an array of propositions, got " + type_name(s), ip));
      std::vector<PropId> ids;
      ids.reserve(s.size());
      for (std::size_t k = 0; k < s.size(); ++k) {
        const std::string kp = ip + "[" + std::to_string(k) + "]";
        if (auto p = check_proposition(s[k], kp, limits)) return fail(*p);
        ids.push_back(symbols.intern(s[k].get_ref<const std::string&>()));
      }
      pmts.emplace_back(std::move(ids));
    }
    const Pmts collapsed = collapse(pmts);
    RelationalTrace out;
    out.length = static_cast<std::int32_t>(collapsed.size());
    for (const auto& f : fluents_from_pmts(collapsed)) out.fluents.push_back({symbols.name(f.prop), f.start, f.end});
    if (out.fluents.size() > limits.max_fluents) {
      return fail(Problem::invalid("the trace has more than " + std::to_string(limits.max_fluents) + " fluents", sp));
    }
    return {std::move(out), {}};
  }
};

// {"fluents": [{"p", "start", "end"}, …], "length"?}: intervals [start, end).
// Without "length" the trace ends at the largest end.
class FluentsFormat final : public TraceFormat {
 public:
  std::string key() const override { return "fluents"; }
  Decoded<RelationalTrace> decode(const nlohmann::json& trace, const std::string& path,
                                  const TraceLimits& limits) const override {
    const auto& fl = trace["fluents"];
    const std::string fp = path + ".fluents";
    if (!fl.is_array()) return fail(Problem::invalid("expected an array of fluents, got " + type_name(fl), fp));
    if (fl.size() > limits.max_fluents) {
      return fail(Problem::invalid("the trace has " + std::to_string(fl.size()) + " fluents; at most " +
                                       std::to_string(limits.max_fluents) + " are accepted", fp));
    }
    RelationalTrace out;
    out.fluents.reserve(fl.size());
    std::int64_t max_end = 0;
    for (std::size_t i = 0; i < fl.size(); ++i) {
      const auto& f = fl[i];
      const std::string ip = fp + "[" + std::to_string(i) + "]";
      if (!f.is_object()) return fail(Problem::invalid("expected an object {p, start, end}, got " + type_name(f), ip));
      for (const auto& [k, v] : f.items()) {
        if (k != "p" && k != "start" && k != "end") return fail(Problem::invalid("unknown member; expected p, start, end", ip + "." + k));
      }
      if (!f.contains("p")) return fail(Problem::invalid("missing member", ip + ".p"));
      if (auto p = check_proposition(f["p"], ip + ".p", limits)) return fail(*p);
      std::int64_t se[2];
      const char* names[2] = {"start", "end"};
      for (int n = 0; n < 2; ++n) {
        const std::string np = ip + "." + names[n];
        if (!f.contains(names[n])) return fail(Problem::invalid("missing member", np));
        const auto& v = f[names[n]];
        if (!v.is_number_integer()) return fail(Problem::invalid("expected an integer step, got " + type_name(v), np));
        se[n] = v.get<std::int64_t>();
        if (se[n] < 0 || se[n] > limits.max_steps) {
          return fail(Problem::invalid("step " + std::to_string(se[n]) + " is outside [0, " +
                                           std::to_string(limits.max_steps) + "]", np));
        }
      }
      if (se[1] < se[0]) {
        return fail(Problem::invalid("end " + std::to_string(se[1]) + " is before start " + std::to_string(se[0]) +
                                         " (intervals are [start, end), end >= start)", ip + ".end"));
      }
      max_end = std::max(max_end, se[1]);
      out.fluents.push_back({f["p"].get<std::string>(), static_cast<std::int32_t>(se[0]), static_cast<std::int32_t>(se[1])});
    }
    std::int64_t length = max_end;
    if (trace.contains("length")) {
      const auto& l = trace["length"];
      if (!l.is_number_integer()) return fail(Problem::invalid("expected an integer, got " + type_name(l), path + ".length"));
      length = l.get<std::int64_t>();
      if (length < max_end) {
        return fail(Problem::invalid("length " + std::to_string(length) + " is less than the largest fluent end " +
                                         std::to_string(max_end), path + ".length"));
      }
      if (length > limits.max_steps) {
        return fail(Problem::invalid("length is above " + std::to_string(limits.max_steps), path + ".length"));
      }
    }
    if (length <= 0) return fail(Problem::invalid("the trace has 0 steps; at least 1 is needed", fp));
    out.length = static_cast<std::int32_t>(length);
    return {std::move(out), {}};
  }
};

}  // namespace

std::optional<Problem> check_proposition(const nlohmann::json& p, const std::string& path, const TraceLimits& limits) {
  if (!p.is_string()) return Problem::invalid("expected a proposition string like \"Collision(a,b)\", got " + type_name(p), path);
  const auto& s = p.get_ref<const std::string&>();
  if (s.empty()) return Problem::invalid("empty proposition", path);
  if (s.size() > limits.max_proposition_bytes) {
    return Problem::invalid("proposition of " + std::to_string(s.size()) + " bytes; at most " +
                                std::to_string(limits.max_proposition_bytes) + " are accepted", path);
  }
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return Problem::invalid("proposition contains a control character", path);
  }
  return std::nullopt;
}

TraceCodecs::TraceCodecs() {
  add(std::make_unique<StatesFormat>());
  add(std::make_unique<FluentsFormat>());
}

void TraceCodecs::add(std::unique_ptr<TraceFormat> format) { formats_.push_back(std::move(format)); }

std::vector<std::string> TraceCodecs::keys() const {
  std::vector<std::string> k;
  for (const auto& f : formats_) k.push_back(f->key());
  return k;
}

Decoded<DecodedTrace> TraceCodecs::decode(const nlohmann::json& trace, const std::string& path) const {
  std::string expected;
  for (const auto& k : keys()) expected += (expected.empty() ? "" : ", ") + k;
  if (!trace.is_object()) {
    return {std::nullopt, Problem::invalid("expected a trace object with one of: " + expected + "; got " + trace.type_name(), path)};
  }
  const TraceFormat* chosen = nullptr;
  for (const auto& f : formats_) {
    if (!trace.contains(f->key())) continue;
    if (chosen != nullptr) {
      return {std::nullopt, Problem::invalid("the trace holds both '" + chosen->key() + "' and '" + f->key() +
                                                 "'; give exactly one of: " + expected, path)};
    }
    chosen = f.get();
  }
  if (chosen == nullptr) return {std::nullopt, Problem::invalid("the trace holds none of: " + expected, path)};
  auto d = chosen->decode(trace, path, limits_);
  if (!d.ok()) return {std::nullopt, d.problem};
  return {DecodedTrace{chosen->key(), std::move(*d.value)}, {}};
}

}  // namespace verbd::api
