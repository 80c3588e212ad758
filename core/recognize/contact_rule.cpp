#include "core/recognize/contact_rule.h"

#include <algorithm>
#include <unordered_map>

#include "core/qual/proposition.h"

namespace verbd {

ContactRule::ContactRule(std::vector<std::string> relations, std::vector<std::string> roles)
    : relations_(std::move(relations)), roles_(std::move(roles)) {}

bool ContactRule::watches(const std::string& lifted) const {
  if (relations_.empty()) return false;
  auto p = parse_proposition(lifted);
  if (!p.ok() || p->args.empty()) return false;
  if (std::find(relations_.begin(), relations_.end(), p->relation) == relations_.end()) return false;
  return std::all_of(p->args.begin(), p->args.end(), [&](const std::string& a) {
    return std::find(roles_.begin(), roles_.end(), a) != roles_.end();
  });
}

void ContactRule::allow(const std::string& lifted) {
  if (!watches(lifted)) return;
  allowed_.insert(lifted);
  auto p = parse_proposition(lifted);
  if (p->args.size() == 2) {
    std::swap(p->args[0], p->args[1]);
    allowed_.insert(p->str());
  }
}

void ContactRule::allow_trace(const Pmts& lifted, const SymbolTable& symbols) {
  if (!enabled()) return;
  std::set<PropId> held;
  for (const State& st : lifted) held.insert(st.props().begin(), st.props().end());
  for (PropId p : held) allow(symbols.name(p));
}

std::optional<PropId> ContactRule::first_break(const Pmts& lifted, const SymbolTable& symbols) const {
  if (!enabled()) return std::nullopt;
  // Per proposition: whether it breaks the rule, decided where it first holds.
  std::unordered_map<PropId, bool> verdict;
  for (const State& st : lifted) {
    for (PropId p : st.props()) {
      auto [it, fresh] = verdict.try_emplace(p, false);
      if (!fresh) continue;
      const std::string& name = symbols.name(p);
      if (!forbidden(name)) continue;
      const bool throughout =
          std::all_of(lifted.begin(), lifted.end(), [&](const State& s) { return s.contains(p); });
      if (breaks(name, throughout)) return p;
    }
  }
  return std::nullopt;
}

}  // namespace verbd
