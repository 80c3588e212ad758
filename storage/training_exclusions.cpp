#include "storage/training_exclusions.h"

#include "storage/codecs.h"
#include "storage/store_internal.h"

namespace verbd::storage {

std::optional<std::string> TrainingExclusions::check(const std::string& verb, std::int64_t verb_id, std::int64_t id,
                                                     const RelationalTrace& trace) {
  if (!check_) return std::nullopt;
  auto why = check_(trace);
  bool fresh = false;
  {
    std::lock_guard lock(mu_);
    if (!why) {
      auto it = excluded_.find(verb_id);
      if (it != excluded_.end()) it->second.erase(id);
      return std::nullopt;
    }
    fresh = excluded_[verb_id].insert_or_assign(id, *why).second;
  }
  if (fresh && on_excluded_) on_excluded_(verb, id, *why);
  return why;
}

Result<TrainingExclusions::Trainable> TrainingExclusions::trainable(const std::string& verb, std::int64_t verb_id,
                                                                    std::int64_t id, std::string_view blob,
                                                                    const std::string& binding_json) {
  auto rel = stored_relational(id, blob);
  if (!rel) return rel.error();
  Trainable t;
  t.excluded = check(verb, verb_id, id, *rel);
  if (!t.excluded) t.lifted = lift(*rel, parse_binding(binding_json));
  return t;
}

void TrainingExclusions::forget(std::int64_t id) {
  std::lock_guard lock(mu_);
  for (auto& [verb, ids] : excluded_) ids.erase(id);
}

std::vector<Store::Excluded> TrainingExclusions::of_verb(std::int64_t verb_id) const {
  std::lock_guard lock(mu_);
  std::vector<Store::Excluded> out;
  auto it = excluded_.find(verb_id);
  if (it != excluded_.end()) {
    for (const auto& [id, why] : it->second) out.push_back({id, why});
  }
  return out;
}

}  // namespace verbd::storage
