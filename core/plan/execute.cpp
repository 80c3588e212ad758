#include "core/plan/execute.h"

#include "core/sim/horizon.h"

namespace verbd {

std::string_view planner_name(PlannerKind kind) {
  switch (kind) {
    case PlannerKind::kUct: return "uct";
    case PlannerKind::kMl: return "ml";
  }
  return "?";
}

std::optional<PlannerKind> parse_planner(std::string_view name) {
  if (name == "uct") return PlannerKind::kUct;
  if (name == "ml") return PlannerKind::kMl;
  return std::nullopt;
}

Result<Execution> execute_verb(const sim::Scenario& scenario, const std::string& verb, const RoleBinding& binding,
                               const VerbModels& models, SymbolTable& symbols, const PlannerOptions& options,
                               const std::atomic<bool>* cancel, const ExecutionProgress& progress) {
  std::int32_t max_actions = 0;
  if (options.max_actions) {
    max_actions = *options.max_actions;
  } else {
    auto h = sim::scene_horizon(scenario, verb, binding);
    if (!h) return h.error();
    max_actions = h->max_actions;
  }
  switch (options.planner) {
    case PlannerKind::kMl: {
      if (models.ml == nullptr) return Error{ErrorCode::kInternal, "the ML planner needs an ML model", "model"};
      MlPlanOptions ml = options.ml;
      ml.max_actions = max_actions;
      return execute_ml(scenario, verb, binding, *models.ml, symbols, ml, cancel, progress);
    }
    case PlannerKind::kUct: {
      if (models.positive == nullptr) {
        return Error{ErrorCode::kInternal, "the UCT planner needs a positive Verb FSM", "model"};
      }
      ExecuteOptions uct = options.uct;
      uct.max_actions = max_actions;
      return execute(scenario, verb, binding, *models.positive, models.negative, symbols, uct, cancel, progress);
    }
  }
  return Error{ErrorCode::kInternal, "unknown planner", "planner"};
}

}  // namespace verbd
