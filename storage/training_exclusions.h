// TrainingExclusions: the stored demonstrations a store's training check
// (StoreOptions::training_check: today's work limits) leaves out of
// training, remembered per verb so that excluded_from_training can list
// them and the owner hears of each one once per process. Shared by both
// Store implementations; internal to storage/.
//
// Thread-safe: any number of threads may call any method at once.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/qual/relational_trace.h"
#include "core/qual/result.h"
#include "storage/store.h"

namespace verbd::storage {

class TrainingExclusions {
 public:
  // Why a stored trace must train nothing (a message naming the limit's
  // flag), or nothing; empty: every trace trains.
  using Check = std::function<std::optional<std::string>(const RelationalTrace&)>;
  // Told once per process of each demonstration the check leaves out.
  using OnExcluded = std::function<void(const std::string& verb, std::int64_t demonstration, const std::string& why)>;

  TrainingExclusions(Check check, OnExcluded on_excluded)
      : check_(std::move(check)), on_excluded_(std::move(on_excluded)) {}

  // What stored labelled demonstration `id` of the verb trains on: its
  // relational form (`blob`, storage/relational_codec.h) lifted by its
  // binding (`binding_json`), unless the check excludes it (then only why).
  // kInternal for a blob that does not decode (a damaged row).
  struct Trainable {
    std::optional<std::string> excluded;
    RelationalTrace lifted;  // empty when excluded
  };
  Result<Trainable> trainable(const std::string& verb, std::int64_t verb_id, std::int64_t id, std::string_view blob,
                              const std::string& binding_json);
  // Why `trace` (demonstration `id` of the verb) may not train, or nullopt;
  // one that may not is remembered and reported once to on_excluded.
  std::optional<std::string> check(const std::string& verb, std::int64_t verb_id, std::int64_t id,
                                   const RelationalTrace& trace);
  // A deleted or unlabelled demonstration is no longer excluded.
  void forget(std::int64_t id);
  // The verb's excluded demonstrations, in id order.
  std::vector<Store::Excluded> of_verb(std::int64_t verb_id) const;

 private:
  Check check_;
  OnExcluded on_excluded_;
  mutable std::mutex mu_;
  std::map<std::int64_t, std::map<std::int64_t, std::string>> excluded_;  // verb id -> demonstration id -> why
};

}  // namespace verbd::storage
