// PgStore: the Store (store.h) on a PostgreSQL database (15 or newer),
// shared by any number of verbd processes.
//
// Every write is one transaction (READ COMMITTED) on a pooled connection,
// committed with synchronous_commit on: a write that returned ok is
// durable. What concurrent writers from many processes must not both do is
// kept apart by the database: unique constraints (two creates of one verb
// name, one idempotency key), row locks (a verb's change counter is bumped
// by an UPDATE of its row, which serializes the bumps; write_models locks
// the verb's row FOR NO KEY UPDATE, so two builds of one verb cannot both
// store a version; set_label and finish_episode lock the row they change)
// and an advisory lock (replace_api_keys). A transaction that fails with a serialization
// failure or a deadlock is run again (PgPool::transaction). Reads run on
// pooled connections, those of several queries in one REPEATABLE READ
// transaction so that they agree.
//
// Replicas. generation() and models_generation() are the values of two
// database sequences, advanced after every commit that changed what they
// count (by the writing process, right after its COMMIT, which then sends
// NOTIFY verbd_generation). A background connection per store LISTENs and
// re-reads both sequences on every notification and at least every
// PgOptions::poll_interval, so that a change committed by another process
// moves this process's counters within about one poll interval (250 ms by
// default; the tests hold it to 1 s) and usually within milliseconds. The
// training listener hears of the change counters other processes bump too:
// the bump sends NOTIFY verbd_changes in its transaction (delivered only if
// it commits) with the writer's instance token, the verb and the new
// value; after the LISTEN connection was lost and comes back, every verb
// with pending training is told once (what was missed meanwhile). The
// calls never block a Store caller.
//
// The schema is versioned and migrated at open (storage/pg_schema.h); a
// database whose version is newer than this code knows is refused.
//
// The methods live in one file per stored entity, like SqliteStore's:
// pg_verbs.cpp, pg_demonstrations.cpp, pg_models.cpp, pg_training_claims.cpp, pg_scenario_sets.cpp,
// pg_executions.cpp, pg_keys.cpp; open, the write plumbing, the watcher and
// the operations in pg_store.cpp, with the helpers they share in
// pg_store_internal.h.
//
// Thread-safe: any number of threads may call any method at once.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "storage/pg_db.h"
#include "storage/pg_schema.h"
#include "storage/store.h"
#include "storage/training_exclusions.h"

namespace verbd::storage {

struct PgOptions {
  std::string uri;  // a libpq connection URI: postgresql://user@host:port/db?…
  // Connections of the pool (each a server process): the most Store calls
  // that run at once; more wait up to pool_wait, then get kUnavailable.
  int pool_size = 16;
  std::chrono::milliseconds pool_wait = std::chrono::seconds(5);
  // How often the watcher re-reads the generations when no notification
  // came (the bound on how late another process's change is seen when a
  // NOTIFY is lost), and how soon it reconnects after losing its connection.
  std::chrono::milliseconds poll_interval = std::chrono::milliseconds(250);
  // As SqliteOptions (storage/sqlite_store.h).
  std::chrono::milliseconds idempotency_ttl = std::chrono::hours(24);
  TrainingExclusions::Check training_check{};
  TrainingExclusions::OnExcluded on_excluded{};
};

class PgStore final : public Store {
 public:
  static constexpr int kSchemaVersion = storage::kPgSchemaVersion;

  // Connects, migrates (storage/pg_schema.h) and starts the watcher.
  // Errors: kUnavailable when the database cannot be reached, kInvalid when
  // it is not a verbd database or is newer, kInternal when a migration fails.
  static Result<std::unique_ptr<PgStore>> open(const PgOptions& options);

  PgStore(const PgStore&) = delete;
  PgStore& operator=(const PgStore&) = delete;
  ~PgStore() override;

  Result<Verb> create_verb(const std::string& name, const std::vector<std::string>& roles,
                           const std::optional<IdempotencyKey>& idem) override;
  Result<std::vector<Verb>> list_verbs() override;
  Result<Paged<Verb>> list_verbs(const Page& page) override;
  Result<Verb> get_verb(const std::string& name) override;
  Result<Verb> get_verb_by_id(std::int64_t id) override;
  Result<Verb> find_verb(const std::string& name) override;
  Status delete_verb(const std::string& name) override;

  Result<Demonstration> add_demonstration(const std::string& verb, const NewDemonstration& demo,
                                          const std::optional<IdempotencyKey>& idem) override;
  Result<Added> add_demonstrations(const std::string& verb, const std::vector<NewDemonstration>& demos,
                                   const std::optional<IdempotencyKey>& idem) override;
  Result<Paged<Demonstration>> list_demonstrations(const std::string& verb, const Page& page,
                                                   const DemonstrationFilter& filter) override;
  Result<Demonstration> get_demonstration(std::int64_t id, bool with_trace) override;
  Result<std::int64_t> delete_demonstration(std::int64_t id) override;
  Result<Demonstration> set_label(std::int64_t id, std::optional<Label> label) override;

  Result<Model> get_model(const std::string& verb, ModelKind kind) override;
  Result<Paged<ModelVersion>> list_model_versions(const std::string& verb, ModelKind kind,
                                                  const Page& page) override;
  Result<std::vector<Model>> list_models(ModelKind kind) override;
  Result<std::vector<std::pair<std::int64_t, RelationalTrace>>> training_traces(const std::string& verb) override;
  Result<std::vector<Excluded>> excluded_from_training(const std::string& verb) override;

  Result<TrainingDelta> training_delta(std::int64_t verb_id, std::int64_t after) override;
  Result<std::vector<TrainingBacklog>> training_backlog(bool every_labelled) override;
  Result<std::vector<Model>> verb_models(std::int64_t verb_id) override;
  Result<std::map<ModelKind, std::int64_t>> model_versions(std::int64_t verb_id) override;
  Result<std::vector<Model>> write_models(std::int64_t verb_id, std::int64_t through,
                                          const std::vector<ModelUpdate>& updates) override;
  Result<TrainingClaim> claim_training(std::int64_t verb_id, const std::string& owner,
                                       std::chrono::milliseconds lease) override;
  Status release_training(std::int64_t verb_id, const std::string& owner) override;
  std::uint64_t models_generation() const override { return models_generation_.load(std::memory_order_acquire); }
  void set_training_listener(TrainingListener listener) override;

  Result<ScenarioSet> create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                          std::int64_t count, const std::optional<IdempotencyKey>& idem) override;
  Result<Paged<ScenarioSet>> list_scenario_sets(const Page& page) override;
  Result<ScenarioSet> get_scenario_set(std::int64_t id, bool with_scenarios) override;

  Result<ExecutionRecord> create_execution(const NewExecution& job) override;
  Result<ExecutionRecord> get_execution(std::int64_t id) override;
  Result<Paged<ExecutionRecord>> list_executions(const ExecutionFilter& filter) override;
  Result<ExecutionRecord> update_execution(std::int64_t id, const ExecutionUpdate& update) override;
  Result<ExecutionRecord> finish_episode(std::int64_t id, const ExecutionUpdate& update,
                                         const NewDemonstration& robot_trace) override;
  Result<std::vector<std::int64_t>> requeue_executions() override;
  Result<std::optional<ExecutionRecord>> claim_execution(const std::string& worker,
                                                         std::chrono::milliseconds lease,
                                                         const StartedEvent& started) override;
  Result<std::vector<HeldExecution>> renew_leases(const std::string& worker, std::chrono::milliseconds lease) override;
  Result<std::vector<std::int64_t>> cancel_requests(const std::string& worker) override;
  Result<ExecutionRecord> request_cancel(std::int64_t id) override;
  Result<std::int64_t> count_waiting_executions() override;
  Result<std::int64_t> append_execution_event(std::int64_t id, const std::string& event,
                                              const std::string& data) override;
  Result<std::vector<ExecutionEvent>> execution_events(std::int64_t id, std::int64_t after,
                                                       std::int32_t limit) override;
  Result<std::int64_t> trim_execution_events(std::int64_t keep) override;

  Result<std::optional<IdempotencyRecord>> find_idempotency(const std::string& key) override;
  Status replace_api_keys(const std::vector<ApiKey>& keys) override;

  Result<StoreStats> stats() override;
  Status ping() override;
  // PostgreSQL checkpoints by itself: nothing to do.
  Status checkpoint() override { return Status::Ok(); }
  std::uint64_t generation() const override { return generation_.load(std::memory_order_acquire); }
  std::optional<Error> write_fault() const override;

  // The token this store's notifications carry (unique per open store).
  const std::string& instance() const { return instance_; }

  // What a write transaction did, for after its COMMIT: the change counters
  // it bumped and whether it changed models or the set of verbs. Reset at
  // the start of every attempt of the transaction.
  struct WriteEffects {
    std::vector<std::pair<std::int64_t, std::int64_t>> bumped;
    bool models_changed = false;
  };

 private:
  explicit PgStore(PgOptions options);

  // Runs `body` (PgConn&, WriteEffects& → R, R a Result<T> or Status) in
  // one write transaction (retried on a serialization failure or deadlock;
  // see PgPool::transaction). After its COMMIT: unless `job_only` (a write
  // of execution jobs or scenarios), the generations advance (the sequences,
  // then this process's counters) and the other processes are notified; the
  // listener hears of the counters the body bumped. Any exception becomes
  // kInternal. Defined in pg_store_internal.h.
  template <typename R, typename F>
  R write(F&& body, bool job_only = false);
  // Runs `body` (PgConn& → R) on a pooled connection, each statement its
  // own snapshot; read_consistent in one REPEATABLE READ READ ONLY
  // transaction. Defined in pg_store_internal.h.
  template <typename R, typename F>
  R read(F&& body);
  template <typename R, typename F>
  R read_consistent(F&& body);

  // After a commit: advances the sequences (and models_generation's when
  // `models`), moves this process's counters to their values and wakes the
  // other processes' watchers.
  void advance_generations(PgConn& conn, bool models);
  // The bump itself: true when it was made.
  bool bump_generations(PgConn& conn, bool models);
  // Leaves a bump (1 or 2, as bump_pending_) to the watcher.
  void owe_bump(int want);
  // Tells the listener of (verb id, change) pairs.
  void tell_listener(const std::vector<std::pair<std::int64_t, std::int64_t>>& changes);
  // Records how a write ended for write_fault().
  void note_write(const Error* error);
  // The watcher thread: LISTEN, poll, reconnect (see the file comment).
  void watch();

  // Helpers that run inside a transaction or a read.
  // The verb named `name`; `counted` false leaves Verb::demonstrations 0
  // (counting costs O(demonstrations): writes skip it).
  Result<Verb> verb_row(PgConn& c, const std::string& name, bool counted);
  // Stores `demos` (their roles checked against the verb's) with
  // labelled_change `change` for those labelled success or violation; their
  // ids, in order.
  Result<std::vector<std::int64_t>> insert_demos(PgConn& c, const Verb& verb,
                                                 const std::vector<const NewDemonstration*>& demos,
                                                 std::int64_t change);
  Result<std::int64_t> bump_changes(PgConn& c, WriteEffects& fx, std::int64_t verb_id);
  Status claim_idempotency(PgConn& c, const IdempotencyKey& idem, const std::string& kind,
                           const std::vector<std::int64_t>& ids);
  Result<std::int64_t> purge_idempotency(PgConn& c, std::int64_t batch);
  std::string idempotency_cutoff() const;
  // `lock`: FOR UPDATE of the job's row, until the transaction ends.
  Result<ExecutionRecord> execution_row(PgConn& c, std::int64_t id, bool lock = false);
  Result<ExecutionRecord> write_execution(std::int64_t id, const ExecutionUpdate& update,
                                          const NewDemonstration* robot_trace);

  PgOptions options_;
  PgPool pool_;
  TrainingExclusions exclusions_;
  std::string instance_;

  std::atomic<std::uint64_t> generation_{1};
  std::atomic<std::uint64_t> models_generation_{1};
  // A bump that failed after its COMMIT (the connection lost then), for the
  // watcher to make: 0 none, 1 the generation, 2 both sequences.
  std::atomic<int> bump_pending_{0};

  std::mutex listener_mu_;  // held while the listener runs, so that replacing it waits for its calls
  TrainingListener listener_;

  mutable std::mutex fault_mu_;
  std::optional<Error> write_fault_;

  std::mutex watch_mu_;
  std::condition_variable watch_cv_;
  bool stopping_ = false;
  bool listening_ = false;  // the watcher's LISTEN is in place (open waits for it)
  std::thread watcher_;  // last: started once the rest exists, joined first
};

}  // namespace verbd::storage
