// RecognitionModels: the in-memory snapshot of every verb's stored Verb FSMs
// ("vfsm-positive", "vfsm-negative") that POST /v1/recognize and live
// streams answer from, rebuilt only when the store's models_generation
// changes (like the Classifier's: models written, verbs created or deleted).
//
// Per verb the snapshot also holds what recognition needs besides the
// machines: the RoleFit that ranks rival assignments ("who did it",
// core/recognize/attribution.h) and the ContactRule (core/recognize/
// contact_rule.h) filled with the contacts the verb's training (success)
// demonstrations held, read from Store::training_traces when the snapshot
// is built — the rule recognize-eval applies, so the daemon serves what the
// experiments measure.
//
// Queries are lifted under each candidate binding by looking propositions up
// in the snapshot's symbol table (a proposition the table lacks is in no
// edge label, so dropping it changes nothing): a snapshot is never written
// after it is built, and may be read from many threads.
//
// Thread-safe: every public method may be called from many threads.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "api/snapshot_cache.h"
#include "core/learn/vfsm.h"
#include "core/qual/proposition.h"
#include "core/qual/result.h"
#include "core/qual/symbol_table.h"
#include "core/recognize/attribution.h"
#include "core/recognize/binding_search.h"
#include "core/recognize/contact_rule.h"
#include "core/recognize/recognizer.h"
#include "storage/store.h"

namespace verbd::api {

struct VerbMachines {
  std::string verb;
  std::vector<std::string> roles;
  Vfsm positive;
  Vfsm negative;
  std::int64_t positive_version = 0;
  std::int64_t negative_version = 0;
  RoleFit fit;           // who did it: ranks rival role assignments
  ContactRule contacts;  // the contacts the training demonstrations held
  // Both machines compiled once, for every binding's recognizer.
  std::shared_ptr<const StreamingRecognizer::Program> program;
  const Vfsm* negative_or_null() const { return negative.empty() ? nullptr : &negative; }
};

struct RecognitionSnapshot {
  std::uint64_t generation = 0;
  SymbolTable symbols;
  std::map<std::string, VerbMachines> verbs;  // verbs with a positive machine
};

// A request's verbs and (partial) binding, checked against a snapshot.
struct RecognitionTarget {
  std::vector<const VerbMachines*> verbs;
  std::vector<VerbRoles> roles;  // of `verbs`, in the same order, for the binding search
  RoleBinding binding;           // role → object, any subset of the verbs' roles
};

// The largest StreamingRecognizer::step_work of the target's verbs: what
// every state costs each of its recognizers, whatever their runs.
std::size_t step_work(const RecognitionTarget& target);

class RecognitionModels {
 public:
  // Borrows the store, which must outlive this.
  explicit RecognitionModels(storage::Store& store) : store_(store) {}
  RecognitionModels(const RecognitionModels&) = delete;
  RecognitionModels& operator=(const RecognitionModels&) = delete;

  // The current snapshot. Errors: the store's (unavailable, internal), or
  // kInternal when a stored machine cannot be read.
  Result<std::shared_ptr<const RecognitionSnapshot>> snapshot();

  // Resolves `verbs` (empty: every verb with a VFSM) and checks the
  // binding's roles. Errors: kNotFound at verbs[i] (unknown verb), kConflict
  // at verbs[i] when a verb asked for has no model, kInvalid at
  // binding.<role> for a role no verb has.
  Result<RecognitionTarget> target(const RecognitionSnapshot& snap, const std::vector<std::string>& verbs,
                                   const RoleBinding& binding);

 private:
  std::shared_ptr<const RecognitionSnapshot> build_snapshot(Error* error);

  storage::Store& store_;
  SnapshotCache<RecognitionSnapshot> cache_;
};

}  // namespace verbd::api
