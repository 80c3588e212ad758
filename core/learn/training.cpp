#include "core/learn/training.h"

#include <nlohmann/json.hpp>

#include "core/qual/fluent.h"

namespace verbd {

SignatureOptions default_signature_options() {
  SignatureOptions o;
  // The rows (each training sequence's aligned uids) are read by no one who
  // reads a stored signature (classification and the k-NN use its tokens),
  // and they grow with every success: kept, a verb's body and its every
  // stored version would grow with N (7.5 MB at 10^4 WW2D successes).
  o.keep_rows = false;
  // Test-time pruning at a quarter of the training sequences: the lowest mean
  // rank over every kerr data set of the fixed grid (docs/learners.md,
  // "Classification"; the rule was written before the sweep was run).
  o.test_fraction = 0.25;
  return o;
}

SequenceOptions default_knn_sequence_options() {
  SequenceOptions o;
  o.partners = 32;
  return o;
}

Signature train_signature(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols,
                          std::size_t max_matches, std::vector<std::size_t>* left_out) {
  Signature sig(default_signature_options());
  for (std::size_t i = 0; i < lifted.size(); ++i) {
    if (!sig.update_within(sequence_of(lifted[i], symbols), max_matches) && left_out) left_out->push_back(i);
  }
  return sig;
}

std::optional<VfsmKind> parse_vfsm_kind(std::string_view name) {
  for (VfsmKind k : {VfsmKind::kSignature, VfsmKind::kCore, VfsmKind::kPaperSignature}) {
    if (name == vfsm_kind_name(k)) return k;
  }
  return std::nullopt;
}

std::string_view vfsm_kind_name(VfsmKind k) {
  switch (k) {
    case VfsmKind::kSignature: return "sig";
    case VfsmKind::kCore: return "core";
    case VfsmKind::kPaperSignature: return "sig-paper";
  }
  return "sig";
}

TrainedVfsm train_vfsm(VfsmKind kind, const std::vector<Pmts>& lifted, const SymbolTable& symbols,
                       double fraction, bool negative) {
  TrainedVfsm out;
  out.traces = lifted.size();
  if (kind == VfsmKind::kCore) {
    out.machine = learn_core_vfsm(lifted);
    return out;
  }
  std::vector<FluentTrace> traces;
  std::vector<Pmts> collapsed;
  for (const Pmts& t : lifted) {
    collapsed.push_back(collapse(t));
    traces.push_back({fluents_from_pmts(collapsed.back()), static_cast<std::int32_t>(collapsed.back().size())});
  }
  if (!traces.empty()) {
    SignatureVfsmOptions o;
    o.fraction = fraction;
    o.generalize = !negative;  // a negative machine stays as specific as its violations
    if (kind == VfsmKind::kPaperSignature) {
      o.support = TokenSupport::kSignatureWeight;
      o.consistent = false;
      o.closed = false;
    }
    SignatureVfsm learned = learn_signature_vfsm(traces, symbols, o);
    out.machine = std::move(learned.machine);
    out.fraction_used = learned.fraction_used;
    out.note = std::move(learned.note);
  }
  // Our learner also keeps what the demonstrations did at each stage, for
  // the planner (the paper's and core-path learners stay as published).
  if (kind == VfsmKind::kSignature) {
    out.machine = out.machine.with_stage_stats(collapsed).with_contact_orders(collapsed, symbols);
  }
  return out;
}

Vfsm learn_vfsm(VfsmKind kind, const std::vector<Pmts>& lifted, const SymbolTable& symbols, double fraction,
                bool negative) {
  return train_vfsm(kind, lifted, symbols, fraction, negative).machine;
}

nlohmann::json train_vfsm_body(const std::vector<RelationalTrace>& lifted, SymbolTable& symbols, bool negative) {
  std::vector<Pmts> pmts;
  pmts.reserve(lifted.size());
  for (const auto& t : lifted) pmts.push_back(pmts_of(t, symbols));
  const TrainedVfsm learned = train_vfsm(VfsmKind::kSignature, pmts, symbols, kVfsmFraction, negative);
  return {{"learner", std::string(vfsm_kind_name(VfsmKind::kSignature))},
          {"fraction", kVfsmFraction},
          {"fraction_used", learned.fraction_used},
          {"note", learned.note},
          {"traces", learned.traces},
          {"machine", learned.machine.to_json(symbols)}};
}

const char* model_kind_name(ModelKind k) {
  switch (k) {
    case ModelKind::kSignature: return "signature";
    case ModelKind::kVfsmPositive: return "vfsm-positive";
    case ModelKind::kVfsmNegative: return "vfsm-negative";
  }
  return "signature";
}

std::optional<ModelKind> parse_model_kind(std::string_view name) {
  for (ModelKind k : kModelKinds) {
    if (name == model_kind_name(k)) return k;
  }
  return std::nullopt;
}

}  // namespace verbd
