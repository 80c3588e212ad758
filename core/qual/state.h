// State: the set of propositions true at one step, as a sorted vector of ids
// without duplicates. Pmts ("propositional multivariate time series"): the
// sequence of states of one trace. Plain values; thread-safe as values are.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/qual/symbol_table.h"

namespace verbd {

// A negated literal, "p does not hold": the id of p with the top bit set.
// Verb FSM labels may carry them (a stage "the leader is at the place and
// the agent is not"); states never do — a state lists what holds, and a
// proposition it does not list is false. Symbol ids stay below 2^30, so the
// bit is free.
inline constexpr PropId kNegated = PropId{1} << 31;
constexpr PropId negated(PropId p) { return p | kNegated; }
constexpr bool is_negated(PropId literal) { return (literal & kNegated) != 0; }
constexpr PropId proposition_of(PropId literal) { return literal & ~kNegated; }

// "Collision(a,b)" or, negated, "!Collision(a,b)".
std::string literal_name(const SymbolTable& symbols, PropId literal);
// The literal of a name as literal_name() writes it, interning the
// proposition.
PropId intern_literal(SymbolTable& symbols, std::string_view name);

class State {
 public:
  State() = default;
  // Sorts and removes duplicates.
  explicit State(std::vector<PropId> props);

  const std::vector<PropId>& props() const { return props_; }
  bool empty() const { return props_.empty(); }
  std::size_t size() const { return props_.size(); }
  bool contains(PropId p) const;
  // True when every proposition of `label` is true in this state.
  bool is_superset_of(const State& label) const;
  // True when this state (of propositions) satisfies `label` (of literals):
  // every proposition of the label holds here and no negated one does.
  // Negated literals sort after all propositions.
  bool satisfies(const State& label) const;

  friend bool operator==(const State&, const State&) = default;
  friend auto operator<=>(const State&, const State&) = default;

 private:
  std::vector<PropId> props_;
};

using Pmts = std::vector<State>;

// Removes consecutive identical states (learning works on collapsed traces).
Pmts collapse(const Pmts& trace);

// As collapse(), also giving for each collapsed state the index of the first
// original step it stands for.
Pmts collapse(const Pmts& trace, std::vector<std::size_t>* first_step);

}  // namespace verbd
