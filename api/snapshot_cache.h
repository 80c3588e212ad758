// SnapshotCache: the in-memory copy of stored models that the classifier and
// the recognizers answer from, rebuilt only when the store's generation
// (a counter of committed changes) moved on.
//
// Thread-safe: readers take a short lock to copy the shared pointer; one
// rebuild runs at a time, and readers that arrive meanwhile wait for it and
// then share its result. A snapshot is immutable once published.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>

namespace verbd::api {

template <typename Snapshot>  // has a member `std::uint64_t generation`
class SnapshotCache {
 public:
  // The current snapshot for `generation()`, building one with `build()`
  // when there is none for it. build() returns nullptr on failure (having
  // said why); the snapshot it returns must carry the generation it read
  // *before* reading the models, so a write during the build makes it stale.
  template <typename Generation, typename Build>
  std::shared_ptr<const Snapshot> get(Generation&& generation, Build&& build) {
    if (auto s = current_for(generation())) return s;
    std::lock_guard rebuild(rebuild_mu_);
    if (auto s = current_for(generation())) return s;  // built while we waited
    std::shared_ptr<const Snapshot> snap = build();
    if (!snap) return nullptr;
    std::lock_guard lock(current_mu_);
    current_ = snap;
    return snap;
  }

 private:
  std::shared_ptr<const Snapshot> current_for(std::uint64_t generation) {
    std::lock_guard lock(current_mu_);
    return current_ && current_->generation == generation ? current_ : nullptr;
  }

  std::mutex rebuild_mu_;
  std::mutex current_mu_;
  std::shared_ptr<const Snapshot> current_;
};

}  // namespace verbd::api
