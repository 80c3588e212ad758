// Attribution ("who did it"): when several assignments of the same objects
// to a verb's roles find the same occurrence (or violation, or event) — a
// machine made of contacts cannot tell go's agent from its place, a contact
// holds both ways — only the assignments that fit the demonstrations best
// are reported: those with the fewest propositions over the verb's roles
// that the demonstrations never held (InFrontOf(place,agent): a place never
// faces anything).
//
// RoleFit is a plain value: filled once, then const (thread-safe to read).
// best_fits and bound_objects are pure.
#pragma once

#include <algorithm>
#include <cstddef>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/learn/vfsm.h"
#include "core/qual/proposition.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// What a verb's demonstrations held, to judge an assignment of its roles.
class RoleFit {
 public:
  RoleFit() = default;
  // From a verb's machines: the lifted propositions the positive machine's
  // demonstrations held (its stage stats) or its labels name, and the
  // negative machine's likewise. Empty — every assignment fits equally —
  // when the positive machine has no stage stats.
  RoleFit(std::vector<std::string> roles, const Vfsm& positive, const Vfsm& negative, const SymbolTable& symbols);

  // Whether a lifted proposition is over the verb's roles alone and was
  // never seen; summed over a trace's propositions under one binding, the
  // misfit of that assignment of roles to objects.
  bool unseen(const std::string& lifted) const;

 private:
  std::vector<std::string> roles_;
  std::set<std::string> seen_;
};

// Among `n` found items, the indices (in order) of those whose assignment
// fits best: items with the same key(i) — their kind and steps, and the set
// of objects bound — are rivals (the same objects doing the same thing,
// their roles assigned differently), and only the rivals with the fewest
// misfit(i) stay.
template <class Key, class Misfit>
std::vector<std::size_t> best_fits(std::size_t n, Key key, Misfit misfit) {
  using K = decltype(key(0));
  std::vector<K> keys;
  keys.reserve(n);
  std::map<K, std::size_t> best;
  for (std::size_t i = 0; i < n; ++i) {
    keys.push_back(key(i));
    auto [it, added] = best.try_emplace(keys.back(), misfit(i));
    if (!added) it->second = std::min(it->second, misfit(i));
  }
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (misfit(i) == best.at(keys[i])) kept.push_back(i);
  }
  return kept;
}

// The objects of a binding, sorted: what rival assignments share.
std::vector<std::string> bound_objects(const RoleBinding& b);

}  // namespace verbd
