// The planner of the maximum-likelihood baseline (Kollar et al., as the
// paper runs it): from the current world, an exhaustive look-ahead of depth
// `depth` over the agent's 9 actions (9^4 = 6561 simulated leaves at the
// default), scoring each leaf by the ML model's log-likelihood of the lifted
// trace so far extended by the leaf's path; execute the first action of the
// best path and replan. Execution stops when no extension of the trace
// improves its likelihood over the trace as it stands, at max_actions, or on
// cancel; the validator then labels the trajectory.
//
// Deterministic: the look-ahead is exhaustive and ties go to the lower
// action index. The look-ahead simulates from world snapshots
// (sim::advance), so planned and executed steps agree exactly. Thread-safe
// in the sense of execute(): independent calls may run in parallel as long
// as each has its own SymbolTable (or the table already holds every lifted
// proposition — construction interns them before planning starts).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/learn/ml_model.h"
#include "core/plan/verb_mdp.h"

namespace verbd {

struct MlPlanOptions {
  std::int32_t depth = 4;         // look-ahead depth (the paper's 4)
  std::int32_t max_actions = 30;  // execution horizon
  std::int32_t threads = 1;       // the 9 first actions' subtrees split across threads
  // Called with each executed step (its action, object states and relational
  // state), before the progress callback; may be empty.
  std::function<void(const sim::TrajectoryStep&)> on_step;
};

// Runs the agent of `scenario` with the ML planner. `binding` maps the
// verb's roles to the scenario's objects. The Execution's accepted/violated
// stay false (the ML model has no machines); simulations counts look-ahead
// leaves, transitions every simulated step of the look-ahead. A verb WW2D
// has no validator for is planned all the same (its verdict stays neither).
// Errors, naming the field: depth or threads below 1, negative max_actions,
// an invalid scenario, a binding that names unknown objects, or — for a
// verb WW2D knows — roles the verb lacks or leaves unbound.
Result<Execution> execute_ml(const sim::Scenario& scenario, const std::string& verb,
                             const RoleBinding& binding, const MlModel& model, SymbolTable& symbols,
                             const MlPlanOptions& options, const std::atomic<bool>* cancel = nullptr,
                             const ExecutionProgress& progress = {});

}  // namespace verbd
