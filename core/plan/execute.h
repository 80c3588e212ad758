// The one "choose a planner and execute a verb": the daemon's execution jobs,
// `verbd execute`, the teaching protocol and execute-eval all run a verb
// through execute_verb(), so they plan alike for the same models, seed and
// options.
//
// Two planners (DESIGN.md §3): kUct plans over the combined world × Verb FSM
// MDP (verb_mdp.h, execute()); kMl is the Kollar maximum-likelihood baseline
// (ml_planner.h, execute_ml()). The models are borrowed, not owned, and must
// outlive the call. Thread-safety as the planners': independent calls may
// run in parallel, each with its own SymbolTable (execution interns the
// lifted propositions).
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/learn/ml_model.h"
#include "core/learn/vfsm.h"
#include "core/plan/ml_planner.h"
#include "core/plan/verb_mdp.h"

namespace verbd {

enum class PlannerKind : std::uint8_t {
  kUct,  // UCT over the positive (and negative) Verb FSM
  kMl,   // the ML baseline's exhaustive look-ahead
};

// "uct" / "ml", as the CLI flags and the REST API spell them.
std::string_view planner_name(PlannerKind kind);
// The kind of a name; nullopt for any other string.
std::optional<PlannerKind> parse_planner(std::string_view name);
// Every name parse_planner accepts, for CLI checks.
inline const std::vector<std::string> kPlannerNames = {"uct", "ml"};

// The models of the verb to execute; only those of the chosen planner are
// read. Borrowed pointers.
struct VerbModels {
  const Vfsm* positive = nullptr;  // kUct: required (the empty machine plans with no goal)
  const Vfsm* negative = nullptr;  // kUct: optional (null: no negative machine)
  const MlModel* ml = nullptr;     // kMl: required
};

struct PlannerOptions {
  PlannerKind planner = PlannerKind::kUct;
  ExecuteOptions uct;  // kUct's settings (UCT, shaping, on_step; its max_actions is replaced, see below)
  MlPlanOptions ml;    // kMl's settings (depth, threads, on_step; its max_actions is replaced, see below)
  // The horizon, for either planner; nullopt: the scene's
  // (sim::scene_horizon, core/sim/horizon.h).
  std::optional<std::int32_t> max_actions;
};

// Executes `verb` on `scenario` with the chosen planner and labels the
// trajectory with the verb's validator (see execute() and execute_ml()),
// for options.max_actions actions at most or, without it, the scene's
// horizon (the Execution's max_actions says which). `binding` maps the
// verb's roles to the scenario's objects. Errors: a model the chosen planner
// needs is missing (kInternal: a caller's bug), plus the planner's own
// (invalid scenario, binding, options).
Result<Execution> execute_verb(const sim::Scenario& scenario, const std::string& verb, const RoleBinding& binding,
                               const VerbModels& models, SymbolTable& symbols, const PlannerOptions& options,
                               const std::atomic<bool>* cancel = nullptr, const ExecutionProgress& progress = {});

}  // namespace verbd
