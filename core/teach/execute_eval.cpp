#include "core/teach/execute_eval.h"

#include <nlohmann/json.hpp>

#include "core/recognize/recognizer.h"

namespace verbd {

Result<ExecuteEvalReport> execute_eval(const DemonstrationSet& demos, const SymbolTable& base,
                                       const ExecuteEvalOptions& o,
                                       const std::function<void(int, int)>& progress) {
  auto it = demos.by_verb.find(o.verb);
  if (it == demos.by_verb.end()) return Error{"no demonstrations of '" + o.verb + "'", "verb"};
  const auto& own = it->second;
  if (own.size() < 2) return Error{"needs at least 2 demonstrations of '" + o.verb + "'", "verb"};
  SymbolTable symbols = base;
  std::vector<Pmts> lifted;
  std::vector<RoleBinding> bindings;
  for (const auto& d : own) {
    bindings.push_back(*sim::bind_roles(d.scenario, o.verb));  // demonstrations are bound
    lifted.push_back(lift_trace(d.trace, bindings.back(), symbols));
  }
  ExecuteEvalReport r;
  r.verb = o.verb;
  r.model = std::string(teach_model_name(o.model));
  r.scenarios = static_cast<std::int32_t>(own.size());
  double planning = 0;
  PlannerOptions planner;
  planner.planner = planner_of(o.model);
  planner.uct = o.execute;
  planner.ml = o.ml_plan;
  planner.max_actions = o.max_actions;
  double horizons = 0;
  for (std::size_t hold = 0; hold < own.size(); ++hold) {
    std::vector<Pmts> training;
    for (std::size_t i = 0; i < own.size(); ++i) {
      if (i != hold) training.push_back(lifted[i]);
    }
    Vfsm positive;
    MlModel ml;
    if (const auto kind = vfsm_kind_of(o.model)) {
      positive = learn_vfsm(*kind, training, symbols, o.fraction);
    } else {
      // The demonstrations' traces hold one state per step: fractions of time.
      ml = MlModel::fit(training);
    }
    auto ex = execute_verb(own[hold].scenario, o.verb, bindings[hold], {&positive, nullptr, &ml}, symbols, planner);
    if (!ex) return ex.error();
    planning += ex->planning_seconds;
    horizons += ex->max_actions;
    r.labels.emplace_back(label_name(ex->verdict.label));
    switch (ex->verdict.label) {
      case Label::kSuccess: ++r.success; break;
      case Label::kViolation: ++r.violation; break;
      case Label::kNeither: ++r.neither; break;
    }
    if (progress) progress(static_cast<int>(hold + 1), static_cast<int>(own.size()));
  }
  r.mean_planning_seconds = planning / static_cast<double>(own.size());
  r.mean_max_actions = horizons / static_cast<double>(own.size());
  return r;
}

nlohmann::json to_json(const ExecuteEvalReport& r) {
  return {{"verb", r.verb},
          {"model", r.model},
          {"scenarios", r.scenarios},
          {"success_rate", r.scenarios ? static_cast<double>(r.success) / r.scenarios : 0.0},
          {"labels", {{"success", r.success}, {"violation", r.violation}, {"neither", r.neither}}},
          {"per_scenario", r.labels},
          {"mean_planning_seconds", r.mean_planning_seconds},
          {"mean_max_actions", r.mean_max_actions}};
}

}  // namespace verbd
