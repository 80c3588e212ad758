// The execution experiment: leave-one-out over a verb's scenarios — learn
// the verb's Verb FSM from the teacher demonstrations of all other
// scenarios, execute it with UCT on the held-out scenario (30 actions), and
// label the robot's trajectory with the verb's validator. With `ml`, the
// Kollar baseline instead: an MlModel fitted on the other scenarios'
// (uncollapsed, lifted) teacher traces, executed with its look-ahead planner.
//
// Deterministic for a seed and thread count; not thread-safe itself (it
// interns into its own copy of the symbol table and runs planner threads).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/training.h"  // learn_vfsm, VfsmKind: the one training recipe
#include "core/plan/ml_planner.h"
#include "core/plan/verb_mdp.h"
#include "core/teach/demonstrations.h"
#include "core/teach/recognize_eval.h"

namespace verbd {

struct ExecuteEvalOptions {
  std::string verb;
  VfsmKind model = VfsmKind::kSignature;
  ExecuteOptions execute;
  double fraction = 0.8;
  bool ml = false;      // the ML baseline instead of a Verb FSM (`model` is then unused)
  MlPlanOptions ml_plan;  // its planner settings, max_actions included
};

struct ExecuteEvalReport {
  std::string verb, model;
  std::int32_t scenarios = 0;
  std::int32_t success = 0, violation = 0, neither = 0;
  double mean_planning_seconds = 0;
  std::vector<std::string> labels;  // per held-out scenario, in order
};

// `progress(i, n)` is called after each held-out scenario when given.
Result<ExecuteEvalReport> execute_eval(const DemonstrationSet& demos, const SymbolTable& symbols,
                                       const ExecuteEvalOptions& options,
                                       const std::function<void(int, int)>& progress = {});

nlohmann::json to_json(const ExecuteEvalReport& r);

}  // namespace verbd
