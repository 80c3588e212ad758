// Executions: the daemon's execution jobs (issue #6 §5) — a bounded queue
// of jobs in the store in front of a fixed pool of simulator worker threads
// that run the planner (UCT over the verb's stored Verb FSMs, or the ML
// baseline fitted at job start on the verb's success demonstrations) on a
// stored scenario.
//
// Every job is a row of the store (storage/store.h ExecutionRecord): its
// normalized request, status, attempts and outcome, so nothing is lost on a
// crash. A worker thread takes a job by claiming it in the store
// (Store::claim_execution) with a lease that this object renews every
// renew_every while the job runs (issue #20), so that any number of
// processes — `verbd serve` with --workers and `verbd worker` — may run the
// jobs of one database: a job whose worker died is claimed again once its
// lease expired (attempts + 1), and a worker that lost its lease cannot
// store an outcome (ExecutionUpdate::worker). A cancel is stored on the row
// (Store::request_cancel): a queued job is cancelled at once, a running one
// is told through the process that runs it — at once when it is this one,
// else at that process's next poll (every `poll`).
//
// Events — queued, started, progress (after each action), and one final
// succeeded | failed | cancelled | interrupted event carrying the job. With
// a store of one process (SQLite, shared_store false) each job of this
// process has an in-memory EventLog (event_log.h) that closes after the
// final event; jobs finished before this process started get a log rebuilt
// from their row (queued, started, final). A running job's log holds at
// most max_actions (≤ 1000, the API's bound) progress events plus four
// others. The logs of finished jobs are kept for the last kept_logs jobs
// and at most kept_log_bytes of event text, whichever is smaller; the
// oldest finished log past either bound is evicted, and events() of an
// evicted job answers kLogEvicted (its record still has the outcome).
// With a shared store (PostgreSQL, shared_store true) the events are stored
// in the database instead (Store::append_execution_event), events() of any
// job reads them from there, polling every 100 ms, and the events of all
// but the kept_logs most recently finished jobs are deleted; a job whose
// events were deleted gets a log rebuilt from its row.
//
// start() re-queues, with a store of one process, the jobs a stopped or
// crashed server left running or interrupted (with a shared store, leases
// do that), then starts the workers. shutdown() stops the running jobs
// (within one planner decision): interrupted with a store of one process
// (the next start re-queues them), handed back as queued (attempts + 1)
// with a shared store, for any worker to take; queued jobs stay queued. A
// teaching episode (storage::NewExecution::episode) that succeeds stores
// its trajectory as a robot demonstration in the transaction that stores
// its outcome (Store::finish_episode, under the same ownership rule).
//
// A job submitted with a model_change (the verb's change counter at
// submit) first waits, cancellably, until the trainer (trainer.h) has
// stored models that include it — or, in a process without a trainer and
// with a shared store (`verbd worker`), until the verb's stored
// trained_through does (polled every `poll`): an episode plans with a
// model that includes every demonstration labelled before it was submitted.
//
// Errors are Result/Status values (core/qual/result.h); the API turns them
// into problem+json. Speaks no HTTP.
//
// Thread-safe: every public method may be called from any thread. The Store
// must outlive the Executions.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/plan/execute.h"
#include "core/plan/verb_mdp.h"
#include "core/qual/result.h"
#include "core/sim/scenario.h"
#include "server/jobs/event_log.h"
#include "server/jobs/trainer.h"
#include "storage/store.h"

namespace verbd::jobs {

struct ExecutionOptions {
  int workers = 1;                 // simulator threads (CPU-bound: at most the cores to spare); 0: none
  std::size_t queue_capacity = 16; // jobs waiting in the store at most; past it submit() fails with kQueueFull
  std::size_t kept_logs = 1000;    // finished jobs whose event logs are kept
  std::size_t kept_log_bytes = std::size_t{64} << 20;  // their event text at most, all together (in memory)
  // The store is shared by several processes (PostgreSQL): events go
  // through it, leases (not start()) re-queue the jobs of dead workers.
  bool shared_store = false;
  // A claimed job's lease, and how often its worker renews it: a worker
  // killed with its jobs leaves them to others after `lease` at most.
  std::chrono::milliseconds lease{10000};
  std::chrono::milliseconds renew_every{2000};
  // How often an idle worker looks for jobs submitted by other processes,
  // and a running job's process for cancel requests made through others.
  std::chrono::milliseconds poll{250};
  // A job claimed for attempt max_attempts + 1 fails instead of running:
  // every attempt past the first followed one that ended without an
  // outcome (its process killed, crashed or stopped), so a job that kills
  // its worker is not run for ever. 0: no bound.
  int max_attempts = 10;
};

// The normalized request of a job, as stored (request_json) and rerun.
struct ExecutionRequest {
  RoleBinding binding;            // role → object, every role of the verb
  PlannerKind planner = PlannerKind::kUct;
  std::int32_t iterations = 500;  // UCT simulations per decision
  std::uint64_t seed = 1;
  // The horizon; nullopt (stored as null): the scene's, sim::scene_horizon,
  // resolved when the job runs.
  std::optional<std::int32_t> max_actions;
  std::int32_t threads = 1;       // root-parallel UCT threads / ML look-ahead threads
  // The verb's change counter when the job was submitted: the job plans
  // with models that include it (it waits for the trainer first). 0: none.
  std::int64_t model_change = 0;

  nlohmann::json to_json() const;
  static std::optional<ExecutionRequest> from_json(const std::string& text);
};

// "scenarios/{set}#{index}": how an episode and the teacher's demonstration
// of the same scenario name it.
std::string episode_scenario_ref(std::int64_t scenario_set, std::int32_t index);

// The `where` of submit()'s errors when the job cannot be queued; the
// message says why and when to retry.
inline constexpr const char* kQueueFull = "execution-queue-full";
inline constexpr const char* kShuttingDown = "shutting-down";
// The `where` of events()'s kNotFound for a job of this process whose
// finished log was evicted (ExecutionOptions::kept_logs, kept_log_bytes).
inline constexpr const char* kLogEvicted = "execution-log-evicted";

class Executions {
 public:
  // `trainer` (borrowed, may be null: jobs do not wait for models) is what
  // a job waits on until the verb's models include its model_change.
  Executions(storage::Store& store, ExecutionOptions options, Trainer* trainer = nullptr);
  Executions(const Executions&) = delete;
  Executions& operator=(const Executions&) = delete;
  ~Executions();  // shutdown()

  // Re-queues the jobs of an earlier run and starts the workers. An error
  // when the store cannot be read.
  Status start();
  // Cancels running jobs (marked interrupted) and joins the workers.
  // Idempotent. Later submits fail with kShuttingDown.
  void shutdown();

  // Stores and queues a validated job. Errors: kUnavailable with where
  // kQueueFull when the queue is full, kUnavailable with where
  // kShuttingDown after shutdown(), or the store's error.
  Result<storage::ExecutionRecord> submit(const storage::NewExecution& job);
  // A queued job is cancelled at once; a running one is asked to stop (it
  // stops within one decision; its record says so once it has). Answers
  // the job as describe() shows it. kNotFound (where "id") for an unknown
  // id, kConflict for a finished job.
  Result<nlohmann::json> cancel(std::int64_t id);

  // The job as the API shows it (request, status, live progress, outcome).
  nlohmann::json describe(const storage::ExecutionRecord& record) const;
  // Reads the events after `*after` (waiting up to `wait`) as SSE text and
  // advances `*after`; sets `finished` once the job has ended and every
  // event was read.
  using EventReader = std::function<std::string(std::int64_t* after, std::chrono::milliseconds wait, bool* finished)>;
  // The job's events; kNotFound (where "id") for an unknown id, and
  // kNotFound (where kLogEvicted) when the finished job's log was evicted.
  Result<EventReader> events(std::int64_t id);
  // Wakes every event reader (shutdown of the HTTP server).
  void wake_readers();

  // Jobs waiting in the store (for this process's workers or others'); 0
  // when the store cannot be read.
  std::size_t queued() const;
  int running() const;
  // Since start: jobs this process's workers claimed and ended (or lost),
  // and lease renewals that failed (the store could not be written).
  std::uint64_t claimed() const { return claimed_.load(); }
  std::uint64_t finished() const { return finished_count_.load(); }
  std::uint64_t lease_renewals_failed() const { return renewals_failed_.load(); }
  // The name this process's workers claim jobs under (host:pid:random:n).
  const std::string& worker_id() const { return worker_id_; }
  // Finished jobs whose logs are kept, and those logs' bytes.
  std::size_t kept_logs() const;
  std::size_t kept_log_bytes() const;
  const ExecutionOptions& options() const { return options_; }

 private:
  struct Job;
  void worker_loop();
  // Store of one process: closes the logs of queued jobs of this process
  // that are gone from the store (deleted with their verb), after a claim
  // found nothing.
  void close_vanished();
  // Renews the leases of the running jobs and polls their cancel requests.
  void keeper_loop();
  // Hands back (queued again) the rows this worker holds that none of its
  // threads runs, once seen so at two renewals in a row.
  void hand_back_orphans(const std::set<std::int64_t>& held_not_running);
  // Publishes an event of the job: to its in-memory log, or to the store
  // when it is shared.
  void publish(const std::shared_ptr<Job>& job, const std::string& event, const nlohmann::json& data);
  // The data of the status event a write to a shared store stores with it
  // (the job's record as `describe` tells it).
  storage::ExecutionEventData stored_status_event() const;
  // The stored events of job `id` as a reader (shared store).
  EventReader stored_events(std::int64_t id);
  // Job `id`'s story rebuilt from its record (queued, started, final).
  std::shared_ptr<EventLog> log_of_record(const storage::ExecutionRecord& rec) const;
  // A job whose run() threw `what`: failed, unless it already finished.
  void fail_thrown(const std::shared_ptr<Job>& job, const std::string& what) noexcept;
  void run(const std::shared_ptr<Job>& job, const storage::ExecutionRecord& claimed);
  // Blocks until the verb's models include `change` (publishing a progress
  // event "waiting-for-model" first). False when the job was cancelled or
  // interrupted meanwhile (finished here) or the wait cannot end (`why`).
  bool wait_for_model(const std::shared_ptr<Job>& job, const storage::ExecutionRecord& rec, std::int64_t change,
                      std::string* why);
  // The final update of a job whose planning was stopped by a cancel: interrupted (shutdown) or cancelled.
  storage::JobStatus stopped_status(const std::shared_ptr<Job>& job);
  // Stores the final status, closes the log and calls the callback.
  // A teaching episode's robot trace is stored with the final status.
  void finish(const std::shared_ptr<Job>& job, const storage::ExecutionUpdate& update,
              const storage::NewDemonstration* robot_trace = nullptr);
  std::shared_ptr<Job> job_locked(std::int64_t id);  // creates the in-memory entry
  // Keeps the finished job's closed log, evicting the oldest past the bounds.
  void retire(const std::shared_ptr<Job>& job);
  // Whether this process ran or queued job `id` (so a missing log was evicted).
  bool ours_locked(std::int64_t id) const;

  storage::Store& store_;
  const ExecutionOptions options_;
  Trainer* const trainer_;
  const std::string worker_id_;
  std::atomic<std::uint64_t> claimed_{0};
  std::atomic<std::uint64_t> finished_count_{0};
  std::atomic<std::uint64_t> renewals_failed_{0};

  mutable std::mutex mu_;
  std::condition_variable cv_;
  // Jobs submitted or re-queued here: a worker claims when it changed
  // since its last empty claim (and, with a shared store, every poll).
  std::uint64_t submitted_ = 0;
  std::map<std::int64_t, std::shared_ptr<Job>> jobs_;  // queued, running, recently finished
  struct Kept {
    std::int64_t id;
    std::size_t bytes;
  };
  std::deque<Kept> finished_;  // retired oldest first
  std::size_t kept_bytes_ = 0;  // sum of finished_'s bytes
  // Jobs of this process: the ones re-queued at start, and every id from the
  // first submitted one on (ids grow).
  std::set<std::int64_t> requeued_;
  std::optional<std::int64_t> first_submitted_;
  int running_ = 0;
  std::set<std::int64_t> orphan_suspects_;  // held here but not running at the last renewal (keeper only)
  bool started_ = false;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
  std::thread keeper_;
};

}  // namespace verbd::jobs
