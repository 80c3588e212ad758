#include "core/teach/teach_model.h"

namespace verbd {

std::optional<TeachModel> parse_teach_model(std::string_view name) {
  if (name == "sig") return TeachModel::kSignature;
  if (name == "core") return TeachModel::kCore;
  if (name == "ml") return TeachModel::kMl;
  if (name == "sig-paper") return TeachModel::kPaperSignature;
  return std::nullopt;
}

std::string_view teach_model_name(TeachModel m) {
  switch (m) {
    case TeachModel::kSignature: return "sig";
    case TeachModel::kCore: return "core";
    case TeachModel::kMl: return "ml";
    case TeachModel::kPaperSignature: return "sig-paper";
  }
  return "?";
}

std::optional<VfsmKind> vfsm_kind_of(TeachModel m) {
  switch (m) {
    case TeachModel::kSignature: return VfsmKind::kSignature;
    case TeachModel::kCore: return VfsmKind::kCore;
    case TeachModel::kPaperSignature: return VfsmKind::kPaperSignature;
    case TeachModel::kMl: return std::nullopt;
  }
  return std::nullopt;
}

PlannerKind planner_of(TeachModel m) { return m == TeachModel::kMl ? PlannerKind::kMl : PlannerKind::kUct; }

}  // namespace verbd
