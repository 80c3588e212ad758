// The models the experiments compare (DESIGN.md §4), by one name each:
// `sig` (signature-pruned Verb FSM, as verbd learns it), `sig-paper` (the
// paper's signature learner), `core` (core-path Verb FSM) and `ml` (the
// Kollar maximum-likelihood baseline). A Verb FSM model is learned with its
// VfsmKind and executed with UCT; ml with its own look-ahead planner.
// Plain values and pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/plan/execute.h"
#include "core/learn/training.h"

namespace verbd {

enum class TeachModel : std::uint8_t { kSignature, kCore, kMl, kPaperSignature };

// "sig" / "core" / "ml" / "sig-paper"; nullopt for any other name.
std::optional<TeachModel> parse_teach_model(std::string_view name);
std::string_view teach_model_name(TeachModel m);
// Every name parse_teach_model accepts, for CLI checks.
inline const std::vector<std::string> kTeachModels = {"sig", "core", "ml", "sig-paper"};

// The Verb FSM learner of a model; nullopt for ml, which has none.
std::optional<VfsmKind> vfsm_kind_of(TeachModel m);
// The planner a model executes with: UCT for the Verb FSM models, the
// look-ahead for ml.
PlannerKind planner_of(TeachModel m);

}  // namespace verbd
