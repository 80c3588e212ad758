#include "core/qual/state.h"

#include <algorithm>

namespace verbd {

State::State(std::vector<PropId> props) : props_(std::move(props)) {
  std::sort(props_.begin(), props_.end());
  props_.erase(std::unique(props_.begin(), props_.end()), props_.end());
}

bool State::contains(PropId p) const { return std::binary_search(props_.begin(), props_.end(), p); }

bool State::is_superset_of(const State& label) const {
  return std::includes(props_.begin(), props_.end(), label.props_.begin(), label.props_.end());
}

bool State::satisfies(const State& label) const {
  const auto& l = label.props_;
  const auto first_negated = std::lower_bound(l.begin(), l.end(), kNegated);
  if (!std::includes(props_.begin(), props_.end(), l.begin(), first_negated)) return false;
  for (auto it = first_negated; it != l.end(); ++it) {
    if (contains(proposition_of(*it))) return false;
  }
  return true;
}

std::string literal_name(const SymbolTable& symbols, PropId literal) {
  const std::string& name = symbols.name(proposition_of(literal));
  return is_negated(literal) ? "!" + name : name;
}

PropId intern_literal(SymbolTable& symbols, std::string_view name) {
  if (!name.empty() && name.front() == '!') return negated(symbols.intern(name.substr(1)));
  return symbols.intern(name);
}

Pmts collapse(const Pmts& trace) { return collapse(trace, nullptr); }

Pmts collapse(const Pmts& trace, std::vector<std::size_t>* first_step) {
  Pmts out;
  if (first_step) first_step->clear();
  for (std::size_t t = 0; t < trace.size(); ++t) {
    if (!out.empty() && out.back() == trace[t]) continue;
    out.push_back(trace[t]);
    if (first_step) first_step->push_back(t);
  }
  return out;
}

}  // namespace verbd
