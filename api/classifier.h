// Classifier: ranks verbs for a query trace, from an immutable snapshot of
// the stored models that is rebuilt only when the store's models_generation
// changes (the trainer wrote models, or a verb was created or deleted; an
// upload alone changes nothing here until its model is built). The k-NN
// set is read with the snapshot, so it follows the models too.
//
// Methods: "signature" ranks verbs by Signature::view().distance over the
// query's qualitative sequence; "knn" votes over every stored success
// demonstration (k nearest, lifted as stored). The query is lifted only when
// the request gives a binding.
//
// Thread-safe: classify() may run on many threads at once; a snapshot is
// shared read-only between them, and at most one thread rebuilds it.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "api/snapshot_cache.h"
#include "core/learn/knn.h"
#include "core/learn/signature.h"
#include "storage/store.h"

namespace verbd::api {

struct RankedVerb {
  std::string verb;
  double distance = 1.0;
  std::optional<double> votes;  // knn only
  std::int64_t model_version = 0;
};

struct Classification {
  std::string method;
  std::size_t sequence_length = 0;
  std::vector<RankedVerb> ranking;  // best first
  // The match values the ranking computes (TokenCounts::matches summed over
  // the verbs ranked), estimated before any is; past the limit given to
  // classify() the ranking is left empty and over_limit set.
  std::size_t work = 0;
  bool over_limit = false;
};

class Classifier {
 public:
  explicit Classifier(storage::Store& store) : store_(store) {}

  // `verbs`: restrict the ranking to these (empty: every verb with a model).
  // Errors: kNotFound naming verbs[i] for an unknown verb, kConflict when no
  // verb asked for has a trained model, kInternal when a stored signature
  // cannot be read, or the store's error.
  Result<Classification> classify(const RelationalTrace& query, const std::vector<std::string>& verbs,
                                  const std::string& method, std::int32_t k,
                                  std::size_t max_work = std::numeric_limits<std::size_t>::max());

 private:
  struct Snapshot;
  Result<std::shared_ptr<const Snapshot>> snapshot();
  Result<std::shared_ptr<const Snapshot>> build_snapshot();

  storage::Store& store_;
  SnapshotCache<Snapshot> cache_;
};

}  // namespace verbd::api
