#include "core/sim/validators.h"

#include <optional>

namespace verbd::sim {

namespace {

// Collision(a,b) or Collision(b,a) in a state; ids looked up once.
class Touch {
 public:
  Touch() = default;  // never true
  Touch(const SymbolTable& symbols, const std::string& a, const std::string& b)
      : ab_(symbols.find("Collision(" + a + "," + b + ")")), ba_(symbols.find("Collision(" + b + "," + a + ")")) {}
  bool operator()(const State& s) const { return (ab_ && s.contains(*ab_)) || (ba_ && s.contains(*ba_)); }

 private:
  std::optional<PropId> ab_, ba_;
};

std::int64_t last(const Pmts& trace) { return static_cast<std::int64_t>(trace.size()) - 1; }

// go, go_via, follow: arrive (with a precondition checked at arrival), then stay.
// `ready(t)` says whether arriving at step t is allowed; it sees steps in order.
template <typename Ready>
Verdict arrive_and_stay(const Pmts& trace, const Touch& at_place, Ready ready) {
  std::int64_t reached = -1;
  for (std::int64_t t = 0; t <= last(trace); ++t) {
    const bool ok = ready(trace[t]);  // updates its own memory of earlier steps
    if (at_place(trace[t])) {
      if (reached < 0) {
        if (!ok) return {Label::kViolation, t};
        reached = t;
      }
    } else if (reached >= 0) {
      return {Label::kViolation, t};
    }
  }
  if (reached >= 0) return {Label::kSuccess, reached};
  return {Label::kNeither, last(trace)};
}

}  // namespace

Result<Verdict> validate(const std::string& verb, const Pmts& trace, const SymbolTable& symbols,
                         const RoleBinding& binding) {
  const VerbInfo* info = find_verb(verb);
  if (info == nullptr) return Error{"unknown verb '" + verb + "' (known: go, go_via, follow, intercept, avoid, meet)", "verb"};
  auto role = [&binding](const std::string& r) -> std::optional<std::string> {
    for (const auto& [name, object] : binding) {
      if (name == r) return object;
    }
    return std::nullopt;
  };
  for (const std::string& r : info->roles) {
    if (!role(r)) return Error{"the binding has no object for role '" + r + "' of " + verb, "binding"};
  }
  const std::string agent = *role("agent"), place = *role("place");
  const Touch at_place(symbols, agent, place);
  if (verb == "go") return arrive_and_stay(trace, at_place, [](const State&) { return true; });
  if (verb == "go_via") {
    const Touch at_waypoint(symbols, agent, *role("waypoint"));
    bool seen = false;
    return arrive_and_stay(trace, at_place, [&](const State& s) { return seen = seen || at_waypoint(s); });
  }
  if (verb == "follow") {
    const Touch leader_at(symbols, *role("leader"), place);
    bool arrived = false;
    return arrive_and_stay(trace, at_place, [&](const State& s) { return arrived = arrived || leader_at(s); });
  }
  if (verb == "intercept") {
    const std::string enemy = *role("enemy");
    const Touch touch(symbols, agent, enemy), enemy_at(symbols, enemy, place);
    for (std::int64_t t = 0; t <= last(trace); ++t) {
      if (touch(trace[t])) return Verdict{Label::kSuccess, t};
      if (enemy_at(trace[t])) return Verdict{Label::kViolation, t};
    }
    return Verdict{Label::kNeither, last(trace)};
  }
  if (verb == "avoid") {
    const Touch touch(symbols, agent, *role("enemy"));
    const auto waypoint = role("waypoint");
    const Touch touch_waypoint = waypoint ? Touch(symbols, agent, *waypoint) : Touch();
    std::int64_t reached = -1;
    for (std::int64_t t = 0; t <= last(trace); ++t) {
      if (touch(trace[t]) || touch_waypoint(trace[t])) return Verdict{Label::kViolation, t};
      if (reached < 0 && at_place(trace[t])) reached = t;
    }
    if (reached >= 0) return Verdict{Label::kSuccess, reached};
    return Verdict{Label::kNeither, last(trace)};
  }
  // meet
  const Touch other_at(symbols, *role("other"), place);
  bool met = false;
  std::int64_t together = -1;  // start of the current run of steps with both at the place
  for (std::int64_t t = 0; t <= last(trace); ++t) {
    const bool a = at_place(trace[t]), both = a && other_at(trace[t]);
    if (met && !a) return Verdict{Label::kViolation, t};
    if (both) {
      met = true;
      if (together < 0) together = t;
    } else {
      together = -1;
    }
  }
  if (together >= 0) return Verdict{Label::kSuccess, together};
  return Verdict{Label::kNeither, last(trace)};
}

std::vector<std::pair<std::string, Verdict>> validate_all(const Scenario& scenario, const Pmts& trace,
                                                          const SymbolTable& symbols) {
  std::vector<std::pair<std::string, Verdict>> out;
  for (const VerbInfo& v : verbs()) {
    const auto binding = bind_roles(scenario, v.name);
    if (!binding) continue;
    auto verdict = validate(v.name, trace, symbols, *binding);
    if (verdict) out.emplace_back(v.name, *verdict);
  }
  return out;
}

}  // namespace verbd::sim
