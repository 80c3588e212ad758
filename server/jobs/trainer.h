// Trainer: builds every verb's models off the write path (issue #16). A
// write that changes which demonstrations of a verb are labelled success or
// violation bumps the verb's change counter in the store and tells the
// trainer (notify, the store's training listener); one trainer thread then
// reads what changed since its last build of that verb
// (Store::training_delta), updates the verb's signature (one alignment per
// added success when every new success has an id above the ones it holds,
// else a retrain over every success in id order, so a caught-up model
// always equals a retrain), retrains a Verb FSM only when its class's set
// changed, and stores the result with one short write (Store::write_models),
// which advances the verb's trained_through. Changes that arrive during a
// build make the verb dirty again: the next build takes them all at once.
//
// Pending training is durable (verbs.changes > verbs.trained_through in the
// store): start() queues every verb with pending training, and every verb
// with a labelled demonstration (to load its state), so a build killed by a
// crash is redone at the next start.
//
// wait() lets a request, an SSE stream or a job block until a change is
// included in the stored models. A failed build (the store busy, the disk
// full, an exception) is logged through the error callback, counted, and
// retried after TrainerOptions::retry_backoff; no exception leaves the
// trainer thread.
//
// Memory: between builds the trainer keeps, per verb, what lets its next
// build read only what changed (the labelled demonstrations lifted, the
// signature and its symbols). That grows with the data, so it is bounded by
// TrainerOptions::max_memory_bytes (verbd serve --max-trainer-memory-mb):
// after each build, while the estimate of all verbs' states together
// (estimated_bytes below: object sizes and heap buffers by size, a fixed
// overhead per heap block; an estimate, not the allocator's count) exceeds
// the budget, whole verb states are evicted, least recently built first,
// the one just built too when it alone is over. An evicted verb's next build
// is a cold one: a full read, seeded from its stored models (a model whose
// training set did not change is kept; the signature is parsed from its
// stored body when it was trained with today's options and its successes
// are still the first ones, and only the successes added since are
// aligned), so the models are the same; only that
// build's read costs more. The bound holds between builds: during a build
// the verb being built is held whole (a Verb FSM retrains from its class's
// whole set), so the peak is the budget plus the largest verb's state.
//
// Several processes on one database (issue #20: API replicas and `verbd
// worker` processes on PostgreSQL, or two processes on one SQLite file):
// each has a trainer, and one at a time builds a verb. Before a build the
// trainer claims the verb in the store (Store::claim_training, a lease
// renewed every third of TrainerOptions::claim_lease while the build runs,
// released after it); a verb another process holds is not built here but
// looked at again every poll_interval, and what that look reads of the
// verb's trained_through wakes this process's waiters once the other
// process stored the change. A process that died mid-build loses its claim
// when the lease runs out and another process builds the verb. Every
// poll_interval the trainer also reads the store's training backlog, so
// that changes written through another process are built even when that
// process is gone, and wait() marks its verb for a look every
// poll_interval until its change is reached, so that a waiter sees a build
// finished elsewhere within about poll_interval. A build that
// another process's stored models overtook re-reads the stored training
// sets before deciding what to retrain (nothing is retrained twice for the
// same set).
//
// Ownership and threading: borrows the Store, which must outlive it. Every
// public method is thread-safe; notify() is cheap (it takes one mutex and
// never touches the store), as the store's listener contract asks. The
// per-verb training state is touched only by the trainer thread. Speaks no
// HTTP.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/learn/training.h"
#include "core/qual/result.h"
#include "storage/store.h"

namespace verbd::jobs {

struct TrainerOptions {
  std::chrono::milliseconds retry_backoff{1000};  // after a failed build, before its retry
  // Told why a build failed (verb id, message); may be empty. Called on the trainer thread.
  std::function<void(std::int64_t verb_id, const std::string& why)> on_error;
  // Bytes (estimated) all verbs' training states may hold between builds;
  // past it the least recently built are evicted. 0: none is kept. (The
  // default's rule: server/serve_config.h, max_trainer_memory_mb.)
  std::size_t max_memory_bytes = std::size_t{256} << 20;
  // This process's name in the store's training claims; empty: the host
  // name, the process id and a random number.
  std::string owner;
  // How long a training claim holds unless renewed (it is renewed every
  // third of it while a build runs): a verb whose builder died is built
  // elsewhere after at most this. The default's rule: a third of the
  // default --max-training-wait-seconds (30 s), so that a request waiting
  // the longest default wait still sees a dead builder's verb taken over.
  std::chrono::milliseconds claim_lease{10000};
  // How often the trainer reads the training backlog, and looks again at a
  // verb another process is building. The default's rule: a tenth of the
  // claim lease.
  std::chrono::milliseconds poll_interval{1000};
  // A success whose alignment with its verb's signature would compute more
  // match values than this is left out of the signature (--max-alignment-work);
  // told of each (verb id, demonstration id, why), on the trainer thread.
  std::size_t max_alignment_work = kDefaultMaxAlignmentWork;
  std::function<void(std::int64_t verb_id, std::int64_t demonstration, const std::string& why)> on_left_out;
};

// Estimates of the bytes a value holds, its object and its heap buffers
// (for the trainer's memory budget; loose, not the allocator's count).
std::size_t estimated_bytes(const RelationalTrace& trace);
std::size_t estimated_bytes(const Signature& signature);
std::size_t estimated_bytes(const SymbolTable& symbols);

// What the trainer last stored for a verb: the change counter its models
// include, and the version of each kind that exists.
struct TrainedState {
  std::int64_t trained_through = 0;
  std::map<ModelKind, std::int64_t> versions;
};

// Build statistics for /metrics.
struct TrainerStats {
  // Upper bounds (seconds) of the build-duration histogram's buckets.
  static constexpr std::array<double, 12> kBuckets = {0.001, 0.005, 0.01, 0.05, 0.1, 0.25,
                                                      0.5,   1.0,   2.5,  5.0,  10.0, 60.0};
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> buckets{};  // cumulative: builds <= kBuckets[i]
    std::uint64_t count = 0;
    double sum = 0;
  };
  std::uint64_t builds_ok = 0;
  std::uint64_t builds_failed = 0;
  std::map<ModelKind, Histogram> seconds;  // time spent training each kind (only kinds that trained)
  std::optional<std::string> last_error;
  std::size_t memory_bytes = 0;  // estimate of the verbs' states held between builds
  std::uint64_t evictions = 0;   // verb states evicted to keep memory_bytes within the budget
  std::uint64_t claims_refused = 0;  // builds left to another process that held the verb's claim
};

class Trainer {
 public:
  Trainer(storage::Store& store, TrainerOptions options);
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;
  ~Trainer();  // shutdown()

  // Sets the store's training listener, queues the backlog and starts the
  // thread. An error when the store cannot be read. Call once.
  Status start();
  // Finishes (or abandons) the build in progress, wakes every waiter and
  // joins the thread. Idempotent; later waits return false at once.
  void shutdown();

  // The verb's change counter reached `change`: mark it dirty.
  void notify(std::int64_t verb_id, std::int64_t change);
  // The verb was deleted (its id may be reused by the next verb created):
  // what is known of it is dropped and whoever waits on it is released.
  void verb_deleted(std::int64_t verb_id);

  // Blocks until the verb's stored trained_through >= change, the deadline,
  // shutdown, *cancel, or the verb is gone; true when it was reached.
  bool wait(std::int64_t verb_id, std::int64_t change, std::chrono::steady_clock::time_point deadline,
            const std::atomic<bool>* cancel = nullptr);

  // What the trainer stored last for the verb in this process (nullopt
  // before its first build here: read the store instead).
  std::optional<TrainedState> trained(std::int64_t verb_id) const;

  const std::string& owner() const { return owner_; }  // its name in the store's training claims
  bool stopped() const;              // shutdown() was called
  bool gone(std::int64_t verb_id) const;  // deleted, as far as the trainer knows (waits on it end)
  std::size_t queue_length() const;  // dirty verbs not yet built
  bool building(std::int64_t verb_id) const;
  TrainerStats stats() const;

 private:
  struct VerbState;
  void loop();
  // Claims the verb and builds it, or learns of the build elsewhere;
  // false when the build failed (retried after the backoff).
  bool claim_and_build(std::int64_t verb_id);
  // One build of the verb; an error leaves it for a retry. `stored_through`:
  // the verb's trained_through as the claim read it (-1: unknown); when
  // another process stored a build since this one's, the stored training
  // sets are read again before anything is retrained.
  Status build(std::int64_t verb_id, std::int64_t stored_through);
  Status build_unguarded(std::int64_t verb_id, std::int64_t stored_through);
  // Tells options_.on_left_out of a success its signature does not hold.
  void left_out_of_signature(std::int64_t verb_id, std::int64_t demonstration) const;
  // Gives up the claim of `verb_id` if this process holds it. A stored
  // build does so before its waiters wake: no write of the build lands
  // after the answers it unblocks.
  void release_claim(std::int64_t verb_id);
  // Reads the training backlog: verbs with changes pending become dirty.
  void poll_backlog();
  // Renews the claim of the build in progress every third of the lease.
  void renew_claims();
  void record_failure(const std::string& error);
  void observe(ModelKind kind, double seconds);
  // The verb was deleted: its state dropped, its waiters released.
  void forget(std::int64_t verb_id);
  void forget_locked(std::int64_t verb_id);  // the part under mu_
  // After a build: evicts the least recently built states while they hold
  // more than the budget, and publishes the estimate.
  void bound_memory();

  storage::Store& store_;
  const TrainerOptions options_;
  const std::string owner_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_;   // the trainer thread: a verb became dirty, or shutdown
  std::condition_variable done_cv_;   // waiters: a build stored, a verb gone, or shutdown
  // Dirty verbs → when their next build may start (now, or after a failure's backoff).
  std::map<std::int64_t, std::chrono::steady_clock::time_point> dirty_;
  // The verbs' stored trained_through as last seen (a build's write, the
  // backlog, or a waiter's read of the store).
  std::map<std::int64_t, std::int64_t> stored_through_;
  std::map<std::int64_t, TrainedState> trained_;  // what this process's builds stored
  std::set<std::int64_t> gone_;                   // verbs deleted (waits on them end)
  std::set<std::int64_t> deleted_;                // deleted verbs whose state the trainer thread still holds
  std::int64_t building_ = 0;                     // the verb being built, 0: none
  bool started_ = false;
  bool listening_ = false;  // the store's training listener is this trainer's (start() to the first shutdown())
  bool stopping_ = false;
  std::atomic<bool> stop_{false};  // stopping_, read by a build between its kinds
  TrainerStats stats_;
  std::condition_variable lease_cv_;  // the renewal thread: shutdown

  // The verb whose claim this process holds (0: none): set by the trainer
  // thread, renewed by the renewal thread; under claim_mu_, which the
  // renewal holds through its store call, so that no renewal lands after
  // the release.
  std::mutex claim_mu_;
  std::int64_t claimed_ = 0;

  // Trainer thread only.
  std::map<std::int64_t, std::unique_ptr<VerbState>> states_;
  std::uint64_t builds_ = 0;  // builds begun, the age of a state (VerbState::built)
  std::chrono::steady_clock::time_point next_poll_{};  // of the training backlog
  std::thread thread_;
  std::thread lease_thread_;
};

}  // namespace verbd::jobs
