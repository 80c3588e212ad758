// Store: the persistence boundary of verbd. The API layer talks only to this
// interface; SqliteStore (sqlite_store.h) is the implementation. It keeps
// verbs, demonstrations (the trace as uploaded and its relational form),
// learned models with versions and the demonstrations each was trained on,
// hashed API keys and idempotency records.
//
// The store trains nothing. A write that changes which of a verb's
// demonstrations are labelled success or violation bumps the verb's change
// counter (Verb::changes) in its transaction and returns; the trainer
// (server/jobs/trainer.h) reads what changed (training_delta), builds the
// models off the write path and stores them with one short write
// (write_models), which advances the verb's trained_through. Training is
// pending while changes > trained_through; both counters are stored, so a
// pending build survives a crash. A write that returned ok is durable.
//
// Threading: every method is safe to call from any number of threads at
// once. Errors are values (Result<T>, Status; core/qual/result.h) whose
// ErrorCode the API maps to an HTTP status; no exception leaves a Store
// method. kUnavailable means the database was busy or could not be written
// (retrying may help); its `where` is kStorageFull when the disk is full.
// kInternal means a stored row could not be read or the disk failed a read,
// write or sync (SQLITE_IOERR). A failed write changes nothing: its
// transaction is rolled back and the next write starts afresh.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/learn/training.h"
#include "core/qual/label.h"
#include "core/qual/proposition.h"
#include "core/qual/relational_trace.h"
#include "core/qual/result.h"

namespace verbd::storage {

// Error::where of a kUnavailable write refused because the disk holding the
// database is full; writes succeed again once space is freed.
inline constexpr const char* kStorageFull = "storage-full";

// Who made a demonstration: the teacher, or the robot (an execution's trace).
enum class Source { kTeacher, kRobot };
std::string_view source_name(Source s);  // "teacher" / "robot"
std::optional<Source> parse_source(std::string_view s);

struct Verb {
  std::int64_t id = 0;
  std::string name;
  std::vector<std::string> roles;  // ordered
  std::string created_at;          // RFC 3339, UTC
  std::int64_t demonstrations = 0; // how many are stored for it
  // Of those, how many carry each label (unlabelled: none); counted with
  // `demonstrations`, all 0 when it is not.
  struct LabelCounts {
    std::int64_t success = 0;
    std::int64_t violation = 0;
    std::int64_t neither = 0;
    std::int64_t unlabelled = 0;
  } labels;
  // The verb's change counter: +1 on every committed write that changed
  // which of its demonstrations are labelled success or violation (or their
  // class). Never decreases while the verb exists.
  std::int64_t changes = 0;
  // The `changes` value the last stored build of its models read; training
  // is pending while changes > trained_through.
  std::int64_t trained_through = 0;
};

// What a client uploads; the store assigns id and timestamps.
struct NewDemonstration {
  Source source = Source::kTeacher;
  std::optional<Label> label;         // none: not labelled yet
  RoleBinding binding;                // roles of the verb → object names
  std::string trace_format;           // "states", "fluents" or "tracks"
  std::string trace_json;             // the trace as uploaded, JSON text
  RelationalTrace relational;         // its relational (fluent) form
  std::optional<std::string> scenario;  // a scenario reference, opaque here
};

struct Demonstration {
  std::int64_t id = 0;
  std::string verb;
  Source source = Source::kTeacher;
  std::optional<Label> label;
  RoleBinding binding;
  std::string trace_format;
  std::int32_t steps = 0;    // length of the relational form
  std::int64_t fluents = 0;  // number of fluents of the relational form
  std::optional<std::string> scenario;
  std::string created_at;
  std::string updated_at;
  // The verb's change counter of the write that last changed this
  // demonstration's training class (0: never labelled success or
  // violation). A model includes the demonstration as it is now once the
  // verb's trained_through >= change.
  std::int64_t change = 0;
  // Filled only by get_demonstration(…, with_trace = true).
  std::optional<std::string> trace_json;
  std::optional<RelationalTrace> relational;
};

// One version of a model in its history, stored as the change of its
// training set against the previous version of the same kind (O(N) in all
// instead of a whole list per version): replaying added/removed from the
// first version gives each version's training set. Bodies of past versions
// are not kept; training is deterministic, so retraining on a version's set,
// in id order, rebuilds it.
struct ModelVersion {
  std::int64_t version = 0;
  std::vector<std::int64_t> added, removed;  // vs the previous version of this kind, ascending
  std::int64_t count = 0;                    // demonstrations it was trained on
  std::int64_t trained_through = 0;          // the verb's change counter the build read (0: before schema 6)
  std::string created_at;
};

// A learned model of a verb: `body` is the model's own JSON
// (Signature::to_json for kind signature, train_vfsm_body for the Verb FSMs).
struct Model {
  std::string verb;
  ModelKind kind = ModelKind::kSignature;
  std::int64_t version = 0;  // 1 for the first training, +1 on each change
  std::string body;
  std::vector<std::int64_t> trained_on;  // demonstration ids, ascending
  std::string updated_at;
  std::int64_t trained_through = 0;  // the verb's trained_through (see Verb)
};

// An idempotency key of a create request: `fingerprint` identifies the
// request (method, path, body hash) so that reuse with another body is
// detected. The record remembers the ids the request created.
struct IdempotencyKey {
  std::string key;
  std::string fingerprint;
};
struct IdempotencyRecord {
  std::string fingerprint;
  std::string kind;  // "verb", "demonstration", "import"
  std::vector<std::int64_t> ids;
};

struct ApiKey {
  std::string name;
  std::string sha256_hex;  // of the secret; the secret itself is never stored
  bool can_write = false;
};

// Which of a verb's demonstrations to list: every one, or those with one
// label (or none: `unlabelled`) and/or one source.
struct DemonstrationFilter {
  std::optional<Label> label;
  bool unlabelled = false;  // only those without a label (then `label` is unset)
  std::optional<Source> source;
};

// Which page of a list to read: up to `size` items with ids above
// `after_id`, in id order.
struct Page {
  std::int32_t size = 50;
  std::int64_t after_id = 0;  // resume after this id (0: first page)
};

// One page of a list: the items, and where the next page starts.
template <typename T>
struct Paged {
  std::vector<T> items;
  std::optional<std::int64_t> next_after_id;  // set when more items follow
};

// A stored list of scenarios (POST /v1/scenarios): `scenarios_json` is a
// JSON array of sim::scenario_to_json objects, filled only by
// get_scenario_set(…, with_scenarios = true).
struct ScenarioSet {
  std::int64_t id = 0;
  std::string name;
  std::int64_t count = 0;
  std::string created_at;
  std::optional<std::string> scenarios_json;
};

// The life of an execution job. queued → running → succeeded (the planner
// ran to the end and the trajectory was labelled) | failed (an error) |
// cancelled (by a client) | interrupted (the server stopped while it ran;
// re-queued at the next start).
enum class JobStatus { kQueued, kRunning, kSucceeded, kFailed, kCancelled, kInterrupted };
std::string_view job_status_name(JobStatus s);
std::optional<JobStatus> parse_job_status(std::string_view s);
inline constexpr JobStatus kJobStatuses[] = {JobStatus::kQueued,    JobStatus::kRunning,
                                             JobStatus::kSucceeded, JobStatus::kFailed,
                                             JobStatus::kCancelled, JobStatus::kInterrupted};

struct NewExecution {
  std::string verb;
  std::int64_t scenario_id = 0;
  std::int32_t index = 0;
  std::string request_json;  // the normalized request (binding, planner, options), JSON text
  bool episode = false;      // a teaching episode (POST /v1/verbs/{verb}/episodes)
  std::optional<IdempotencyKey> idempotency = std::nullopt;  // recorded in the creating transaction (kReplay when used)
};

struct ExecutionRecord {
  std::int64_t id = 0;
  std::string verb;
  std::int64_t scenario_id = 0;
  std::int32_t index = 0;
  std::string request_json;
  JobStatus status = JobStatus::kQueued;
  std::int32_t attempts = 1;                // 1 + the times it was re-queued after a stop
  std::optional<std::string> result_json;   // the outcome, when it ran to an end
  std::optional<std::string> error;         // failed: why
  std::optional<std::int64_t> model_version;
  std::string created_at;
  std::optional<std::string> started_at;
  std::optional<std::string> finished_at;
  bool episode = false;
  // An episode's robot trace, stored as a demonstration when the job
  // succeeded (finish_episode); kept even if that demonstration is deleted.
  std::optional<std::int64_t> demonstration_id;
  // The worker that holds the job while it runs (claim_execution), and
  // whether a client asked that worker to cancel it (request_cancel).
  std::optional<std::string> worker;
  bool cancel_requested = false;
};

// The data (one JSON text) of an event of a job, made from its record as a
// write leaves it: such an event is stored in that write's transaction, so
// the job's story and its row never disagree.
using ExecutionEventData = std::function<std::string(const ExecutionRecord&)>;

// A status change: running stamps started_at (and clears the outcome of an
// earlier attempt); succeeded, failed, cancelled and interrupted stamp
// finished_at.
//
// `worker`, when given, is the ownership rule of jobs claimed with
// claim_execution: the update is refused (kConflict naming "worker") unless
// the job is running and still claimed by that worker — a worker whose
// lease expired (another took the job) cannot store a second outcome. A
// final status (and interrupted) releases the claim.
struct ExecutionUpdate {
  JobStatus status = JobStatus::kRunning;
  std::optional<std::string> result_json;
  std::optional<std::string> error;
  std::optional<std::int64_t> model_version;
  std::optional<std::string> worker = std::nullopt;
  // When set, the event named after the new status (append_execution_event)
  // is stored with this data in the same transaction.
  ExecutionEventData event = nullptr;
};

// A job a worker holds (renew_leases): whether a client asked to cancel it.
struct HeldExecution {
  std::int64_t id = 0;
  bool cancel_requested = false;
};

// One stored event of a job (append_execution_event): its id (1, 2, … per
// job, across attempts), its name and its data (one JSON text).
struct ExecutionEvent {
  std::int64_t id = 0;
  std::string event;
  std::string data;
};

struct ExecutionFilter {
  std::optional<std::string> verb;
  std::optional<JobStatus> status;
  std::optional<bool> episode;  // only teaching episodes (true) or only plain jobs (false)
  Page page;
};

// Counts for /metrics and /readyz.
struct StoreStats {
  std::int64_t verbs = 0;
  std::int64_t demonstrations = 0;
  std::int64_t models = 0;
  std::int64_t scenario_sets = 0;
  std::vector<std::pair<JobStatus, std::int64_t>> executions;  // every status, in kJobStatuses order
  int schema_version = 0;
};

// The ids an import (add_demonstrations) created, in order, and the verb's
// change counter after it.
struct Added {
  std::vector<std::int64_t> ids;
  std::int64_t change = 0;
};

// One demonstration of a training read, as it is now.
struct TrainingDemo {
  std::int64_t id = 0;
  std::optional<Label> label;           // now; none/neither: it trains nothing any more
  RelationalTrace lifted;               // lifted under its binding (empty when it trains nothing)
  std::optional<std::string> excluded;  // over today's work limits (training_check): why; trains nothing
};

// A training read (Store::training_delta).
struct TrainingDelta {
  std::int64_t verb_id = 0;
  std::string verb;
  std::int64_t through = 0;           // the verb's changes as read (same read transaction)
  bool full = false;                  // `changed` holds every success/violation demonstration
  std::vector<TrainingDemo> changed;  // labelled_change > after (full: every labelled one), id order
  std::vector<std::int64_t> removed;  // deleted since `after`, ascending (empty when full)
};

// A verb whose models may need a build (Store::training_backlog).
struct TrainingBacklog {
  std::int64_t verb_id = 0;
  std::int64_t changes = 0;
  std::int64_t trained_through = 0;
};

// The answer to Store::claim_training: whether the claim was granted, and
// the verb's counters read in the same transaction (what a process that
// was refused learns of the build going on elsewhere).
struct TrainingClaim {
  bool granted = false;
  std::int64_t changes = 0;
  std::int64_t trained_through = 0;
};

// What a build writes for one kind (Store::write_models). `body` nullopt:
// the kind has nothing to train on; its model is deleted (its history stays).
struct ModelUpdate {
  ModelKind kind = ModelKind::kSignature;
  std::optional<std::string> body;
  std::vector<std::int64_t> trained_on;  // demonstration ids (sorted by the store)
};

class Store {
 public:
  using Added = storage::Added;
  using TrainingDemo = storage::TrainingDemo;
  using TrainingDelta = storage::TrainingDelta;
  using TrainingBacklog = storage::TrainingBacklog;
  using ModelUpdate = storage::ModelUpdate;
  using TrainingClaim = storage::TrainingClaim;

  virtual ~Store() = default;

  // Verbs. create_verb fails with kConflict when the name exists (and
  // kReplay when `idem` was used already); get_verb / get_verb_by_id /
  // delete_verb with kNotFound naming "verb" when there is none.
  virtual Result<Verb> create_verb(const std::string& name, const std::vector<std::string>& roles,
                                   const std::optional<IdempotencyKey>& idem) = 0;
  virtual Result<std::vector<Verb>> list_verbs() = 0;  // by name, every one (for the model caches)
  // One page of the verbs, in id (creation) order.
  virtual Result<Paged<Verb>> list_verbs(const Page& page) = 0;
  virtual Result<Verb> get_verb(const std::string& name) = 0;
  virtual Result<Verb> get_verb_by_id(std::int64_t id) = 0;
  // get_verb without the count of its demonstrations (Verb::demonstrations
  // is 0), which costs O(demonstrations): for the answers of writes and the
  // model routes, which need the verb's id, roles and training counters
  // only, so that they stay flat in N.
  virtual Result<Verb> find_verb(const std::string& name) = 0;
  // Deletes the verb with its demonstrations and models.
  virtual Status delete_verb(const std::string& name) = 0;

  // Demonstrations. The binding's roles must be roles of the verb (kInvalid
  // naming "binding.<role>" otherwise). A demonstration labelled success or
  // violation bumps the verb's change counter; its `change` says which
  // build will include it.
  virtual Result<Demonstration> add_demonstration(const std::string& verb, const NewDemonstration& demo,
                                                  const std::optional<IdempotencyKey>& idem) = 0;
  // Adds many in one transaction (the Lisp import): all or none; the
  // counter is bumped once for the whole import when it holds a labelled
  // one. Returns their ids in order and the verb's change counter after
  // the import.
  virtual Result<Added> add_demonstrations(const std::string& verb, const std::vector<NewDemonstration>& demos,
                                           const std::optional<IdempotencyKey>& idem) = 0;
  // kNotFound for an unknown verb. Those `filter` keeps, in id order.
  virtual Result<Paged<Demonstration>> list_demonstrations(const std::string& verb, const Page& page,
                                                           const DemonstrationFilter& filter) = 0;
  // kNotFound naming "id" when there is none. delete_demonstration returns
  // the change it made (0 when the deleted one trained nothing); set_label
  // bumps the counter when the label moves the demonstration into, out of
  // or between {success, violation} (null <-> neither does not).
  virtual Result<Demonstration> get_demonstration(std::int64_t id, bool with_trace) = 0;
  virtual Result<std::int64_t> delete_demonstration(std::int64_t id) = 0;
  virtual Result<Demonstration> set_label(std::int64_t id, std::optional<Label> label) = 0;

  // Models. get_model fails with kNotFound when the verb (naming "verb") or
  // its model of `kind` (naming "kind") does not exist; its trained_on is
  // the set the stored body was built from (a demonstration deleted since
  // stays there until the next build).
  virtual Result<Model> get_model(const std::string& verb, ModelKind kind) = 0;
  // Every verb's model of `kind` (bodies, without training sets), by verb name.
  virtual Result<std::vector<Model>> list_models(ModelKind kind) = 0;
  // One page of the verb's model history of `kind`, oldest first, paged by
  // version number (Page::after_id is a version); empty when it never had
  // one. kNotFound for an unknown verb.
  virtual Result<Paged<ModelVersion>> list_model_versions(const std::string& verb, ModelKind kind,
                                                          const Page& page) = 0;
  // The lifted relational traces of a verb's success demonstrations that
  // may train, in id order (the classifier's k-NN, recognition, the ML
  // planner): what its signature is trained on once the training caught up.
  virtual Result<std::vector<std::pair<std::int64_t, RelationalTrace>>> training_traces(const std::string& verb) = 0;
  // The verb's labelled demonstrations that train none of its models because
  // they are over today's work limits (stored before the limits existed, or
  // written around the API), in id order, each with why (naming the limit's
  // flag). Empty for a store that checks nothing; kNotFound for an unknown
  // verb.
  struct Excluded {
    std::int64_t id = 0;
    std::string why;
  };
  virtual Result<std::vector<Excluded>> excluded_from_training(const std::string& verb) {
    (void)verb;
    return std::vector<Excluded>{};
  }

  // ---- Training: what the trainer (server/jobs/trainer.h) calls.

  // What changed in the verb's training sets since its counter was `after`,
  // in one read transaction. after == 0 reads the whole set (full). `after`
  // should be the through of the caller's last stored build: when it is
  // below the stored trained_through, removals older than that were
  // consumed and the read is full instead. kNotFound naming "verb" when the
  // verb is gone.
  virtual Result<TrainingDelta> training_delta(std::int64_t verb_id, std::int64_t after) = 0;

  // Verbs with pending training (changes > trained_through), and, with
  // `every_labelled`, also every verb that has a success/violation
  // demonstration (the trainer's warm-up at start), by id.
  virtual Result<std::vector<TrainingBacklog>> training_backlog(bool every_labelled) = 0;

  // The verb's stored models with bodies and current training sets, by kind
  // (trainer cold start), each with the verb's trained_through. Empty vector:
  // none. kNotFound naming "verb" when the verb is gone.
  virtual Result<std::vector<Model>> verb_models(std::int64_t verb_id) = 0;

  // The version of each kind of model the verb has now, without bodies or
  // training sets (O(kinds)): what the answers of writes report before this
  // process's trainer has built the verb. Empty map: none (also for an
  // unknown verb).
  virtual Result<std::map<ModelKind, std::int64_t>> model_versions(std::int64_t verb_id) = 0;

  // One write transaction: for each update whose trained_on differs from the
  // stored training set (or whose kind has no model yet), a new version —
  // the models row, model_training changed by the diff, a model_versions row
  // with added/removed/count/trained_through; an update with an equal
  // training set keeps its version and body. Version numbers continue the
  // kind's history, also after its model was deleted. Then the verb's
  // trained_through = through, and the removals it consumed are dropped.
  // The stored sets are read and diffed before the write transaction, which
  // applies only the differences. Each kind at most once. through equal to
  // the stored trained_through rebuilds the same change (a warm-up finding
  // the stored models out of date). Refused with kConflict when through <
  // the stored trained_through (a stale build),
  // through > the verb's changes (not a read of this verb) or a model
  // changed between that read and the write (another build of the verb);
  // kNotFound naming "verb" when the verb is gone. Advances generation(), and
  // models_generation() unless it changed nothing. Returns the verb's models after the write (versions and
  // times; bodies empty and without training sets: the caller has them), by kind.
  virtual Result<std::vector<Model>> write_models(std::int64_t verb_id, std::int64_t through,
                                                  const std::vector<ModelUpdate>& updates) = 0;

  // Training claims: with several processes on one database (issue #20),
  // one at a time builds a verb. claim_training grants `owner` (a process's
  // unique name) the verb until `lease` from now when nobody holds it, when
  // `owner` holds it already (a renewal) or when the holder's lease ran out
  // (it died or stalled); otherwise granted is false. Either way it returns
  // the verb's changes and trained_through as read in its transaction after
  // the claim, so a granted claim's trained_through includes every build
  // whose claim was released before.
  // release_training gives the claim up (nothing when `owner` does not hold
  // it). The claim is advisory: write_models still refuses a stale build
  // with kConflict, so a build whose lease ran out and was taken over wastes
  // work but stores nothing wrong. A deleted verb's claim goes with it.
  // kNotFound naming "verb" when the verb is gone. Job writes: they do not
  // advance generation().
  virtual Result<TrainingClaim> claim_training(std::int64_t verb_id, const std::string& owner,
                                               std::chrono::milliseconds lease) = 0;
  virtual Status release_training(std::int64_t verb_id, const std::string& owner) = 0;

  // Increases on every committed change to models or to the set of verbs
  // (create/delete verb, write_models), not on demonstration writes: what the
  // classifier and recognition snapshots are keyed on, so that uploads do not
  // make every classify/recognize re-read every model. Never blocks.
  virtual std::uint64_t models_generation() const = 0;

  // Called after every commit that bumped a verb's change counter, with the
  // verb and the counter's new value, on the writing thread after COMMIT
  // (never for a write that rolled back). It must be cheap and must not call
  // the store's write methods (they would wait for themselves); an exception
  // it throws is swallowed. Set before serving; setting another (or an empty
  // one) returns once no call of the previous one runs, so that its owner
  // may then be destroyed.
  using TrainingListener = std::function<void(std::int64_t verb_id, std::int64_t change)>;
  virtual void set_training_listener(TrainingListener listener) = 0;

  // Scenario sets. `scenarios_json` must already be validated (a JSON array
  // of `count` scenarios); the store keeps it as given. get_scenario_set:
  // kNotFound naming "scenario".
  virtual Result<ScenarioSet> create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                                  std::int64_t count, const std::optional<IdempotencyKey>& idem) = 0;
  virtual Result<Paged<ScenarioSet>> list_scenario_sets(const Page& page) = 0;
  virtual Result<ScenarioSet> get_scenario_set(std::int64_t id, bool with_scenarios) = 0;

  // Execution jobs. create_execution stores a queued job (kNotFound naming
  // "verb" or "scenario", kInvalid naming "index"); get_execution and
  // update_execution fail with kNotFound naming "id". Job writes do not
  // advance generation(): they change no demonstration or model.
  virtual Result<ExecutionRecord> create_execution(const NewExecution& job) = 0;
  virtual Result<ExecutionRecord> get_execution(std::int64_t id) = 0;
  virtual Result<Paged<ExecutionRecord>> list_executions(const ExecutionFilter& filter) = 0;
  virtual Result<ExecutionRecord> update_execution(std::int64_t id, const ExecutionUpdate& update) = 0;
  // update_execution for a teaching episode, storing in the same
  // transaction its robot trace as an unlabelled demonstration of the verb
  // and linking it (demonstration_id) — unless an earlier attempt already
  // did. kInvalid when the job is not an episode or the trace has a label.
  // This write does advance generation() (a new demonstration).
  virtual Result<ExecutionRecord> finish_episode(std::int64_t id, const ExecutionUpdate& update,
                                                 const NewDemonstration& robot_trace) = 0;
  // At start: jobs left running (a crash) or interrupted (a stop) go back to
  // queued with attempts + 1. Returns every queued job's id, oldest first.
  virtual Result<std::vector<std::int64_t>> requeue_executions() = 0;

  // Execution jobs across processes (issue #20): workers claim jobs with a
  // lease they renew. claim_execution gives `worker` the oldest claimable
  // job — queued, interrupted (attempts + 1) or running with an expired (or
  // no) lease (attempts + 1: its worker died) — as running, leased until
  // now + `lease`; nullopt when there is none. Two workers never hold one
  // job (PostgreSQL: SELECT … FOR UPDATE SKIP LOCKED). `started`, when set,
  // gives the data of the job's "started" event (append_execution_event),
  // stored in the claim's own transaction: a worker killed just after its
  // claim still leaves that attempt in the job's story.
  using StartedEvent = ExecutionEventData;
  virtual Result<std::optional<ExecutionRecord>> claim_execution(const std::string& worker,
                                                                 std::chrono::milliseconds lease,
                                                                 const StartedEvent& started) = 0;
  // Extends to now + `lease` the lease of every running job `worker` still
  // holds, and returns them (a job of the worker that is missing was taken
  // by another after its lease expired).
  virtual Result<std::vector<HeldExecution>> renew_leases(const std::string& worker,
                                                          std::chrono::milliseconds lease) = 0;
  // The running jobs of `worker` a client asked to cancel (a read: polled).
  virtual Result<std::vector<std::int64_t>> cancel_requests(const std::string& worker) = 0;
  // A client's cancel: a queued or interrupted job is cancelled at once
  // (the record answered is final); a running one is marked
  // cancel_requested for the worker that holds it (the record answered is
  // still running). kNotFound naming "id"; kConflict for a finished job.
  virtual Result<ExecutionRecord> request_cancel(std::int64_t id) = 0;
  // Jobs waiting for a worker (queued or interrupted): the queue bound.
  virtual Result<std::int64_t> count_waiting_executions() = 0;

  // Events of jobs, stored so that any process can serve them.
  // append_execution_event gives the event the job's next id (1 + its last
  // one) and returns it; kNotFound naming "id" for an unknown job.
  virtual Result<std::int64_t> append_execution_event(std::int64_t id, const std::string& event,
                                                      const std::string& data) = 0;
  // The job's events after event `after`, oldest first, `limit` at most.
  virtual Result<std::vector<ExecutionEvent>> execution_events(std::int64_t id, std::int64_t after,
                                                               std::int32_t limit) = 0;
  // Deletes the events of finished jobs except those of the `keep` most
  // recently finished; how many events it deleted.
  virtual Result<std::int64_t> trim_execution_events(std::int64_t keep) = 0;

  // Idempotency: the record of a key, if it was used (nullopt otherwise).
  virtual Result<std::optional<IdempotencyRecord>> find_idempotency(const std::string& key) = 0;

  // API keys: replace the stored set (hashes and scopes, a record of the
  // keys the server was started with) in one transaction; kInvalid naming
  // "api_keys" for a duplicate name or hash.
  virtual Status replace_api_keys(const std::vector<ApiKey>& keys) = 0;

  // Operations.
  virtual Result<StoreStats> stats() = 0;
  // Cheap round trip to the database, for /readyz: kUnavailable when the
  // file cannot be read or its schema is not this code's.
  virtual Status ping() = 0;
  // Checkpoints the WAL into the main file (used at shutdown); kUnavailable
  // when a reader blocks it.
  virtual Status checkpoint() = 0;
  // Increases on every committed change to demonstrations or models (a
  // superset of models_generation()). Never blocks.
  virtual std::uint64_t generation() const = 0;
  // Why the last write failed (the disk full, an I/O error), or nullopt
  // when it succeeded: for /readyz, which reports the store degraded while
  // reads are still served. Never blocks.
  virtual std::optional<Error> write_fault() const { return std::nullopt; }
};

}  // namespace verbd::storage
