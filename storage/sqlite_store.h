// SqliteStore: the Store (store.h) on one SQLite file.
//
// WAL journal, synchronous=FULL, foreign_keys=ON and busy_timeout on every
// connection. Writes run on one writer thread (storage/writer.h) that owns
// the writer connection (callers wait for their write's result). Writes
// handed in while the writer is busy form a batch (group commit, up to
// SqliteOptions::max_batch): one BEGIN IMMEDIATE … COMMIT, so one fsync,
// for all of them, each write in a savepoint of its own so that a failing
// write fails alone; a caller hears of its write only after the COMMIT, so
// an acknowledged write is on disk as before, while concurrent uploads no
// longer pay an fsync each. BEGIN IMMEDIATE waits for the file lock (up to
// the busy timeout) instead of failing on upgrade; no write trains (the trainer,
// server/jobs/trainer.h, does, and stores its models with write_models), so
// a write's cost does not grow with the demonstrations stored. Reads use a
// pool of connections, one per thread at a time, each read its own short
// transaction.
//
// The schema is versioned and migrated at open (storage/schema.h); a file
// whose version is newer than this code knows is refused.
//
// The methods live in one file per stored entity: verbs.cpp,
// demonstrations.cpp, models.cpp, training_claims.cpp, scenario_sets.cpp,
// executions.cpp, keys.cpp, stats.cpp; open/close and the read/write plumbing in
// sqlite_store.cpp, with the helpers they share in sqlite_store_internal.h.
//
// Thread-safe: any number of threads may call any method at once.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "storage/schema.h"
#include "storage/sqlite_db.h"
#include "storage/store.h"
#include "storage/training_exclusions.h"
#include "storage/writer.h"

namespace verbd::storage {

struct SqliteOptions {
  std::string path = "verbd.db";
  int busy_timeout_ms = 5000;
  // The SQLite VFS (registered by name) every connection opens the file
  // with; empty: SQLite's default. Lets a process put its own layer under
  // the store (encryption, tracing, or a test's fault injection).
  std::string vfs{};
  // An idempotency record older than this is forgotten: find_idempotency
  // no longer sees it and its key may be claimed again. Expired records are
  // purged at open and, a bounded batch at a time, by every claim.
  std::chrono::milliseconds idempotency_ttl = std::chrono::hours(24);
  // Today's work limits for stored demonstrations: why a stored trace must
  // train no model (a message naming the limit's flag), or nothing. The
  // server passes the upload route's own check (api/limits.h), so that a
  // demonstration stored before a limit existed, or written around the API,
  // cannot make every later training of its verb pay its work. It is
  // applied wherever stored traces are read for training (training_delta,
  // training_traces). Called on reader threads. Empty: every stored
  // demonstration trains.
  std::function<std::optional<std::string>(const RelationalTrace&)> training_check{};
  // Told once per process of each demonstration training_check leaves out
  // (the server logs a warning).
  std::function<void(const std::string& verb, std::int64_t demonstration, const std::string& why)> on_excluded{};
  // The most writes one transaction (one fsync) commits together: writes
  // queued while the writer is busy go in one batch (group commit; see
  // storage/writer.h), up to this many.
  std::size_t max_batch = 256;
};

class SqliteStore final : public Store {
 public:
  // The schema version this code writes; files with a larger one are refused.
  static constexpr int kSchemaVersion = storage::kSchemaVersion;

  // Opens or creates the file and migrates it (a file from before schema 6
  // comes out with its labelled verbs pending training; one from before 7
  // has every relational form converted, which reads and rewrites the whole
  // demonstrations table once). Errors: kUnavailable when the file cannot be
  // opened, kInvalid when it is not a verbd database or is newer, kInternal
  // when a migration fails (a stored relational form that does not decode
  // names its demonstration; the file is left as it was).
  static Result<std::unique_ptr<SqliteStore>> open(const SqliteOptions& options);

  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;
  ~SqliteStore() override;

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
  std::uint64_t models_generation() const override {
    return models_generation_.load(std::memory_order_acquire);
  }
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
  Status checkpoint() override;
  std::uint64_t generation() const override { return generation_.load(std::memory_order_acquire); }
  std::optional<Error> write_fault() const override;
  // Write batches committed or failed so far (a test hook: concurrent
  // writes group into fewer batches than writes).
  std::uint64_t write_batches() const { return writer_.batches(); }
  // Writes handed in and waiting for the writer (a test hook).
  std::size_t queued_writes() { return writer_.queued(); }

 private:
  explicit SqliteStore(SqliteOptions options, std::unique_ptr<SqliteDb> writer);

  class Reader;  // a pooled read connection, returned when destroyed
  Reader reader();

  // Runs `body` (SqliteDb& → R, R a Result<T> or Status) on the writer
  // thread inside SAVEPOINT … RELEASE in its batch's transaction (BEGIN
  // IMMEDIATE … COMMIT, one for every write the writer batched; see
  // storage/writer.h), rolling back to the savepoint when it returns an
  // error or throws, and returns its result once the batch ended: a write
  // whose transaction did not commit fails with the transaction's error.
  // A commit advances generation() unless `job_only` (a write of execution
  // jobs or scenarios, which no cached model depends on),
  // models_generation() when the body set models_changed_, and then tells
  // the listener of the counters the body bumped (bump_changes) — per write
  // that committed, in order. Defined in sqlite_store_internal.h.
  template <typename R, typename F>
  R write(F&& body, bool job_only = false);
  // What one write of a batch did, for after the batch ended.
  struct WriteEffects {
    std::optional<std::size_t> txn;  // index in txns_ of the transaction it ran in
    bool lost_txn = false;           // its failure made SQLite roll back that whole transaction
    int rc = 0;                      // the SQLite code it failed with (0: SQLITE_OK)
    std::vector<std::pair<std::int64_t, std::int64_t>> bumped;
    bool models_changed = false;
  };
  template <typename R, typename F>
  R write_here(F& body, WriteEffects& fx);
  // After the batch ended: `result` becomes the error of fx's transaction
  // when it did not commit; the counters, write_fault() and the listener
  // hear of the write.
  template <typename R>
  void finish_write(R& result, const WriteEffects& fx, bool job_only);
  // Ends the batch in progress: COMMIT of its open transaction (writer
  // thread, called by writer_).
  Status end_batch();
  // Records how a write ended for write_fault(): `rc` is the SQLite code it
  // failed with (SQLITE_OK and no error: it committed). Only a full disk or
  // an I/O error sets the fault; only a commit clears it.
  void note_write(int rc, const Error* error);

  // Helpers that run inside a transaction (writer) or a read.
  // The verb named `name`; `counted` false leaves Verb::demonstrations 0
  // (counting costs O(demonstrations): writes skip it).
  Result<Verb> verb_row(SqliteDb& db, const std::string& name, bool counted = true);
  // Stores `demo`; `change` is its labelled_change (0 unless it is labelled
  // success or violation).
  Result<std::int64_t> insert_demo(SqliteDb& db, const Verb& verb, const NewDemonstration& demo,
                                   std::int64_t change);
  // Records `idem` (kReplay when a live record holds the key; an expired
  // one is replaced) and purges a batch of expired records.
  Status claim_idempotency(SqliteDb& db, const IdempotencyKey& idem, const std::string& kind,
                           const std::vector<std::int64_t>& ids);
  // Deletes up to `batch` expired idempotency records; how many it deleted.
  Result<std::int64_t> purge_idempotency(SqliteDb& db, std::int64_t batch);
  // The created_at before which an idempotency record has expired.
  std::string idempotency_cutoff() const;
  Result<ExecutionRecord> execution_row(SqliteDb& db, std::int64_t id);
  Result<ExecutionRecord> write_execution(std::int64_t id, const ExecutionUpdate& update,
                                          const NewDemonstration* robot_trace);

  // Bumps the verb's change counter in this transaction and returns its new
  // value; the listener hears of it after COMMIT.
  Result<std::int64_t> bump_changes(SqliteDb& db, std::int64_t verb_id);
  SqliteOptions options_;
  std::unique_ptr<SqliteDb> writer_db_;
  // What the transaction in progress did, for after its COMMIT (writer
  // thread only): the change counters it bumped, and whether it changed
  // models or the set of verbs.
  std::vector<std::pair<std::int64_t, std::int64_t>> bumped_;
  bool models_changed_ = false;
  // The transactions of the batch in progress (more than one when SQLite
  // rolled one back by itself after an error): how each ended (an error:
  // it did not commit, `rc` the SQLite code). Writer thread only; reset at
  // the first write of each batch (txns_batch_: the batch they belong to).
  struct TxnEnd {
    std::optional<Error> error;
    int rc = 0;
  };
  std::vector<TxnEnd> txns_;
  std::uint64_t txns_batch_ = 0;
  bool txn_open_ = false;  // txns_.back() is open (BEGIN done, COMMIT not yet)
  TrainingListener listener_;  // set and called on the writer thread only

  std::mutex pool_mu_;
  std::vector<std::unique_ptr<SqliteDb>> idle_readers_;

  TrainingExclusions exclusions_;  // what options_.training_check leaves out

  std::atomic<std::uint64_t> generation_{1};
  std::atomic<std::uint64_t> models_generation_{1};

  mutable std::mutex fault_mu_;
  std::optional<Error> write_fault_;  // see write_fault()

  Writer writer_;  // last: its thread stops (after the queued writes) before the rest goes
};

}  // namespace verbd::storage
