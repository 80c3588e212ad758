// The training recipe: the one place that turns labelled, lifted traces of
// a verb into its models — the signature (classification), the positive and
// negative Verb FSMs (recognition and execution), and the model body the
// daemon stores. The daemon (storage, inside its write transactions), the
// CLI (`verbd learn`, `verbd execute`) and the experiments (recognize-eval,
// execute-eval, teaching) all call these functions, so what the experiments
// measure is what the daemon serves. (The ML baseline has one fitting
// function already, MlModel::fit in core/learn/ml_model.h.)
//
// Inputs are lifted traces (object names replaced by role names, see
// core/qual/relational_trace.h). Training is deterministic: the same traces
// in the same order give the same model. Pure functions; thread-safe given
// distinct SymbolTables (functions taking a non-const table intern into it).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/learn/signature.h"
#include "core/learn/vfsm.h"
#include "core/qual/relational_trace.h"
#include "core/qual/state.h"
#include "core/qual/symbol_table.h"

namespace verbd {

// ---------------------------------------------------------------- signature

// The options every signature is trained with and measured by: SignatureOptions'
// defaults without rows, and test-time pruning at 0.25 (the pool rule's
// choice; SignatureOptions{} keeps Kerr's 0.5).
SignatureOptions default_signature_options();

// The representation the k-NN compares (classify-cv and POST /v1/classify):
// the default window, each fluent related to at most 32 partners (the pool
// rule's choice, docs/learners.md; the signature keeps them all).
SequenceOptions default_knn_sequence_options();

// The match values (alignment_matches, core/learn/alignment.h) one training
// alignment may compute; a sequence past it is left out of its signature, in
// classify-cv as in the daemon (one rule for both). Kerr's largest is 1.8e7
// (mocap; docs/results.md "Alignment work"): this is 11 times that, about 2–4 s
// of one core. The daemon's --max-alignment-work defaults to it.
inline constexpr std::size_t kDefaultMaxAlignmentWork = 200'000'000;

// A signature trained on the (already lifted) traces in order; a trace whose
// alignment passes `max_matches` is left out, and its index added to
// `left_out` when given.
Signature train_signature(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols,
                          std::size_t max_matches = kDefaultMaxAlignmentWork,
                          std::vector<std::size_t>* left_out = nullptr);

// ---------------------------------------------------------------- Verb FSMs

// Which Verb FSM learner. sig: the signature learner as verbd runs it
// (SignatureVfsmOptions defaults, with stage statistics and contact orders
// for the planner) — the daemon's; sig-paper: the paper's (signature
// weights, no consistency step, open labels); core: core paths.
enum class VfsmKind : std::uint8_t { kSignature, kCore, kPaperSignature };
std::optional<VfsmKind> parse_vfsm_kind(std::string_view name);  // "sig" / "core" / "sig-paper"
std::string_view vfsm_kind_name(VfsmKind k);
// Every name parse_vfsm_kind accepts, for CLI checks.
inline const std::vector<std::string> kVfsmKindNames = {"sig", "sig-paper", "core"};

// The signature learner's default fraction (keep tokens seen in at least
// 80 % of the traces; learn_signature_vfsm lowers it when pruning leaves
// nothing).
inline constexpr double kVfsmFraction = 0.8;

// A learned machine with what the learner reports about it.
struct TrainedVfsm {
  Vfsm machine;
  double fraction_used = 0;  // the signature learners' fraction after the fallback; 0 for core or no trace
  std::string note;          // the learner's remark (e.g. that it lowered the fraction)
  std::size_t traces = 0;    // how many traces it was trained on
};

// Learns a verb's machine from lifted traces (each collapsed first). With
// `negative`, the negative machine from violations: it stays as specific as
// its violations (SignatureVfsmOptions::generalize off). With no trace the
// signature learners give the empty machine (core: learn_core_vfsm's answer).
TrainedVfsm train_vfsm(VfsmKind kind, const std::vector<Pmts>& lifted, const SymbolTable& symbols,
                       double fraction = kVfsmFraction, bool negative = false);

// train_vfsm's machine alone.
Vfsm learn_vfsm(VfsmKind kind, const std::vector<Pmts>& lifted, const SymbolTable& symbols,
                double fraction = kVfsmFraction, bool negative = false);

// The Verb FSM the daemon stores for a verb ("vfsm-positive" from its
// successes, with `negative` "vfsm-negative" from its violations): the sig
// learner at kVfsmFraction over the lifted traces, as a model body
// {"learner":"sig","fraction","fraction_used","note","traces",
// "machine": Vfsm::to_json}. Interns the traces' propositions.
nlohmann::json train_vfsm_body(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols,
                               bool negative = false);

// ---------------------------------------------------------------- model kinds

// The kinds of model the daemon stores per verb (a row of `models` each).
enum class ModelKind : std::uint8_t { kSignature, kVfsmPositive, kVfsmNegative };
inline constexpr ModelKind kModelKinds[] = {ModelKind::kSignature, ModelKind::kVfsmPositive,
                                            ModelKind::kVfsmNegative};
// "signature", "vfsm-positive", "vfsm-negative" (a static string).
const char* model_kind_name(ModelKind k);
std::optional<ModelKind> parse_model_kind(std::string_view name);

}  // namespace verbd
