// SqliteStore: the Store (store.h) on one SQLite file.
//
// WAL journal, synchronous=FULL, foreign_keys=ON and busy_timeout on every
// connection. Writes run on one writer thread that owns the writer
// connection (callers wait for their write's result); each starts with BEGIN
// IMMEDIATE, so it waits for the file lock (up to the busy timeout) instead
// of failing on upgrade. Training runs there too, so its large scratch
// buffers exist once, not once per server thread. Reads use a pool of
// connections, one per thread at a time, each read its own short transaction.
//
// The schema is versioned by PRAGMA user_version and migrated at open in one
// transaction; a file whose version is newer than this code knows is
// refused. The writer keeps the current signature of each verb in memory
// (loaded from the file on first use) so that an upload aligns one new
// sequence instead of re-reading the model.
//
// Thread-safe: any number of threads may call any method at once.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <thread>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/learn/signature.h"
#include "storage/sqlite_db.h"
#include "storage/store.h"

namespace verbd::storage {

struct SqliteOptions {
  std::string path = "verbd.db";
  int busy_timeout_ms = 5000;
};

class SqliteStore final : public Store {
 public:
  // The schema version this code writes; files with a larger one are refused.
  static constexpr int kSchemaVersion = 4;

  // Opens or creates the file and migrates it. Errors: kUnavailable when the
  // file cannot be opened, kInvalid when it is not a verbd database or is newer.
  static StoreResult<std::unique_ptr<SqliteStore>> open(const SqliteOptions& options);

  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;
  ~SqliteStore() override;

  StoreResult<Verb> create_verb(const std::string& name, const std::vector<std::string>& roles,
                                const std::optional<IdempotencyKey>& idem) override;
  StoreResult<std::vector<Verb>> list_verbs() override;
  StoreResult<Verb> get_verb(const std::string& name) override;
  StoreResult<Verb> get_verb_by_id(std::int64_t id) override;
  StoreResult<Done> delete_verb(const std::string& name) override;

  StoreResult<Demonstration> add_demonstration(const std::string& verb,
                                               const NewDemonstration& demo,
                                               const std::optional<IdempotencyKey>& idem) override;
  StoreResult<std::vector<std::int64_t>> add_demonstrations(
      const std::string& verb, const std::vector<NewDemonstration>& demos,
      const std::optional<IdempotencyKey>& idem) override;
  StoreResult<DemonstrationPage> list_demonstrations(const std::string& verb,
                                                     const Page& page) override;
  StoreResult<Demonstration> get_demonstration(std::int64_t id, bool with_trace) override;
  StoreResult<Done> delete_demonstration(std::int64_t id) override;
  StoreResult<Demonstration> set_label(std::int64_t id, std::optional<Label> label) override;

  StoreResult<Model> get_model(const std::string& verb, const std::string& kind) override;
  StoreResult<std::vector<ModelVersion>> list_model_versions(const std::string& verb,
                                                             const std::string& kind) override;
  StoreResult<std::vector<Model>> list_models(const std::string& kind) override;
  StoreResult<std::vector<std::pair<std::int64_t, RelationalTrace>>> training_traces(
      const std::string& verb) override;

  StoreResult<ScenarioSet> create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                               std::int64_t count, const std::optional<IdempotencyKey>& idem) override;
  StoreResult<ScenarioSetPage> list_scenario_sets(const Page& page) override;
  StoreResult<ScenarioSet> get_scenario_set(std::int64_t id, bool with_scenarios) override;

  StoreResult<ExecutionRecord> create_execution(const NewExecution& job) override;
  StoreResult<ExecutionRecord> get_execution(std::int64_t id) override;
  StoreResult<ExecutionPage> list_executions(const ExecutionFilter& filter) override;
  StoreResult<ExecutionRecord> update_execution(std::int64_t id, const ExecutionUpdate& update) override;
  StoreResult<ExecutionRecord> finish_episode(std::int64_t id, const ExecutionUpdate& update,
                                              const NewDemonstration& robot_trace) override;
  StoreResult<std::vector<std::int64_t>> requeue_executions() override;

  StoreResult<std::optional<IdempotencyRecord>> find_idempotency(const std::string& key) override;

  StoreResult<Done> replace_api_keys(const std::vector<ApiKey>& keys) override;
  StoreResult<std::vector<ApiKey>> list_api_keys() override;

  StoreResult<StoreStats> stats() override;
  StoreResult<Done> ping() override;
  StoreResult<Done> checkpoint() override;
  std::uint64_t generation() const override { return generation_.load(std::memory_order_acquire); }

 private:
  explicit SqliteStore(SqliteOptions options, std::unique_ptr<SqliteDb> writer);

  class Reader;  // a pooled read connection, returned when destroyed
  Reader reader();

  // Runs `body` inside BEGIN IMMEDIATE … COMMIT on the writer thread,
  // rolling back when it returns an error, and returns its result. A commit
  // advances generation() unless `job_only` (a write of execution jobs or
  // scenarios, which no cached model depends on).
  template <typename T, typename F>
  StoreResult<T> write(F&& body, bool job_only = false);
  // Runs `job` on the writer thread and waits for it.
  void on_writer(const std::function<void()>& job);
  template <typename T, typename F>
  StoreResult<T> write_here(F& body, bool job_only);
  StoreResult<ExecutionRecord> execution_row(SqliteDb& db, std::int64_t id);
  StoreResult<ExecutionRecord> write_execution(std::int64_t id, const ExecutionUpdate& update,
                                               const NewDemonstration* robot_trace);
  void writer_loop();

  // Helpers that run on the writer inside a transaction.
  StoreResult<Verb> verb_row(SqliteDb& db, const std::string& name);
  StoreResult<Done> insert_demo(SqliteDb& db, const Verb& verb, const NewDemonstration& demo,
                                std::int64_t* id);
  StoreResult<Done> claim_idempotency(SqliteDb& db, const IdempotencyKey& idem,
                                      const std::string& kind,
                                      const std::vector<std::int64_t>& ids);
  StoreResult<Done> train_incremental(SqliteDb& db, const Verb& verb,
                                      const std::vector<std::pair<std::int64_t, RelationalTrace>>& lifted);
  StoreResult<Done> retrain(SqliteDb& db, std::int64_t verb_id);
  StoreResult<Done> write_signature(SqliteDb& db, std::int64_t verb_id, const Signature& sig,
                                    const std::vector<std::int64_t>* added_ids, bool replace_all);
  StoreResult<Signature*> cached_signature(SqliteDb& db, std::int64_t verb_id);
  // Retrains the verb's Verb FSMs (also at open, for verbs of an older file
  // that have labelled demonstrations but no machines yet) ("vfsm-positive" from its success
  // demonstrations, "vfsm-negative" from its violations) from the stored
  // traces; a kind gets a new version only when its training set changed.
  // Both are deleted when the verb has neither.
  StoreResult<Done> rebuild_vfsms(SqliteDb& db, std::int64_t verb_id);
  StoreResult<Done> write_model(SqliteDb& db, std::int64_t verb_id, const std::string& kind,
                                const std::string& body, const std::vector<std::int64_t>& ids);

  SqliteOptions options_;
  std::unique_ptr<SqliteDb> writer_;
  // Writer-side model state, used only on the writer thread.
  SymbolTable writer_symbols_;
  std::unordered_map<std::int64_t, Signature> signatures_;
  std::vector<std::int64_t> touched_;  // verbs whose cached signature changed in this transaction

  std::mutex pool_mu_;
  std::vector<std::unique_ptr<SqliteDb>> idle_readers_;

  std::atomic<std::uint64_t> generation_{1};

  std::mutex queue_mu_;
  std::condition_variable queue_cv_;
  std::deque<std::function<void()>*> queue_;
  bool stopping_ = false;
  std::thread writer_thread_;  // last: started after everything above exists
};

}  // namespace verbd::storage
