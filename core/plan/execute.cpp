#include "core/plan/execute.h"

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
  switch (options.planner) {
    case PlannerKind::kMl:
      if (models.ml == nullptr) return Error{ErrorCode::kInternal, "the ML planner needs an ML model", "model"};
      return execute_ml(scenario, verb, binding, *models.ml, symbols, options.ml, cancel, progress);
    case PlannerKind::kUct:
      if (models.positive == nullptr) {
        return Error{ErrorCode::kInternal, "the UCT planner needs a positive Verb FSM", "model"};
      }
      return execute(scenario, verb, binding, *models.positive, models.negative, symbols, options.uct, cancel,
                     progress);
  }
  return Error{ErrorCode::kInternal, "unknown planner", "planner"};
}

}  // namespace verbd
