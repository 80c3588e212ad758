// The execution experiment: leave-one-out over a verb's scenarios — learn
// the verb's Verb FSM from the teacher demonstrations of all other
// scenarios, execute it with UCT on the held-out scenario (for the scene's
// horizon, sim::scene_horizon, unless max_actions is given), and
// label the robot's trajectory with the verb's validator. With `ml`, the
// Kollar baseline instead: an MlModel fitted on the other scenarios'
// (uncollapsed, lifted) teacher traces, executed with its look-ahead planner.
//
// Both run through execute_verb (core/plan/execute.h), as the daemon does.
// Deterministic for a seed and thread count; safe to run beside other calls
// on the same const inputs (it interns into its own copy of the symbol
// table); it runs planner threads itself. Errors: a verb with fewer than 2
// demonstrations, or a planner error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/training.h"  // learn_vfsm, VfsmKind: the one training recipe
#include "core/plan/execute.h"
#include "core/teach/demonstrations.h"
#include "core/teach/teach_model.h"

namespace verbd {

struct ExecuteEvalOptions {
  std::string verb;
  TeachModel model = TeachModel::kSignature;  // ml: the ML baseline instead of a Verb FSM
  ExecuteOptions execute;  // the UCT planner's settings (Verb FSM models)
  double fraction = 0.8;
  MlPlanOptions ml_plan;  // the ML planner's settings
  std::optional<std::int32_t> max_actions;  // the horizon; nullopt: each scene's (sim::scene_horizon)
};

struct ExecuteEvalReport {
  std::string verb, model;
  std::int32_t scenarios = 0;
  std::int32_t success = 0, violation = 0, neither = 0;
  double mean_planning_seconds = 0;
  double mean_max_actions = 0;      // the horizons the episodes ran with
  std::vector<std::string> labels;  // per held-out scenario, in order
};

// `progress(i, n)` is called after each held-out scenario when given.
Result<ExecuteEvalReport> execute_eval(const DemonstrationSet& demos, const SymbolTable& symbols,
                                       const ExecuteEvalOptions& options,
                                       const std::function<void(int, int)>& progress = {});

nlohmann::json to_json(const ExecuteEvalReport& r);

}  // namespace verbd
