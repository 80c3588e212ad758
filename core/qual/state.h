// State: the set of propositions true at one step, as a sorted vector of ids
// without duplicates. Pmts ("propositional multivariate time series"): the
// sequence of states of one trace. Plain values; thread-safe as values are.
#pragma once

#include <cstdint>
#include <vector>

#include "core/qual/symbol_table.h"

namespace verbd {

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
