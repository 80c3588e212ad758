// ContactRule: the forbid-relations rule of recognition. A Verb FSM learned
// from positives alone cannot say "never touches": avoid's machine accepts an
// intercept (the agent reaches the place, having hit the enemy on its way).
// The rule rejects a recognized trace that holds a *contact* — a lifted
// proposition of one of the rule's relations (by default Collision) whose
// arguments are all roles of the verb — that no training demonstration held,
// unless it holds at every step of the trace: then it is the scene (a
// waypoint lying on the place), not something done in it.
//
// A contact has no direction: a demonstration that held Collision(agent,place)
// allows Collision(place,agent) too (WW2D always gives both orders, so this
// only matters for traces a client wrote by hand).
//
// The rule judges the whole trace, not the occurrence's span: a trace is
// recognized as the verb when the machine finds an occurrence in it and the
// rule passes over every step of it. recognize-eval and the teaching
// protocol (score_recognition), POST /v1/recognize and live streams all
// apply this one rule, so that the daemon serves what the experiments
// measure.
//
// A plain value: build it (allow()) on one thread, then const methods may be
// called from many.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/qual/state.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// The relations the rule watches unless told otherwise: in WW2D, contact is
// the relation whose absence defines verbs (avoid: never touch the enemy).
// The spatial relations vary between demonstrations and are not listed.
inline const std::vector<std::string> kContactRelations = {"Collision"};

class ContactRule {
 public:
  // Off: rejects nothing.
  ContactRule() = default;
  // Watches the propositions of `relations` over `roles` (the verb's roles);
  // no relation: off.
  ContactRule(std::vector<std::string> relations, std::vector<std::string> roles);

  bool enabled() const { return !relations_.empty(); }

  // Whether a lifted proposition is a contact the rule watches: one of its
  // relations, at least one argument, every argument a role.
  bool watches(const std::string& lifted) const;
  // A training demonstration held `lifted` (ignored unless watched).
  void allow(const std::string& lifted);
  // Every proposition of a lifted training trace.
  void allow_trace(const Pmts& lifted, const SymbolTable& symbols);
  // A watched contact no training demonstration held (in either order).
  bool forbidden(const std::string& lifted) const { return watches(lifted) && !allowed_.count(lifted); }
  // Whether a proposition that held at some step of a trace breaks the rule:
  // forbidden, and not held at every step (`held_throughout`).
  bool breaks(const std::string& lifted, bool held_throughout) const {
    return !held_throughout && forbidden(lifted);
  }
  // The first proposition of a lifted trace (in step order, then id order)
  // that breaks the rule; nullopt when the trace passes.
  std::optional<PropId> first_break(const Pmts& lifted, const SymbolTable& symbols) const;

 private:
  std::vector<std::string> relations_;
  std::vector<std::string> roles_;
  std::set<std::string> allowed_;
};

}  // namespace verbd
