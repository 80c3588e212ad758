#include "server/jobs/executions.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "core/learn/ml_model.h"
#include "core/plan/execute.h"
#include "core/sim/horizon.h"
#include "core/sim/tracks.h"
#include "core/sim/world.h"
#include "server/jobs/binding_json.h"
#include "server/jobs/heap_trim.h"
#include "server/jobs/instance_id.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"
#include "storage/codecs.h"

namespace verbd::jobs {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

json opt_json(const std::optional<std::string>& s) { return s ? json(*s) : json(nullptr); }

json parse_or_null(const std::optional<std::string>& text) {
  if (!text) return nullptr;
  auto j = json::parse(*text, nullptr, false);
  return j.is_discarded() ? json(nullptr) : j;
}

// The outcome of a run as stored in the job's result.
json result_json(const Execution& ex, bool labelled, const SymbolTable& symbols) {
  return {{"label", labelled ? json(label_name(ex.verdict.label)) : json(nullptr)},
          {"decided_step", labelled ? json(ex.verdict.step) : json(nullptr)},
          {"accepted", ex.accepted},
          {"violated", ex.violated},
          {"planning_seconds", ex.planning_seconds},
          {"simulations", ex.simulations},
          {"transitions", ex.transitions},
          {"actions", ex.trajectory.steps.empty() ? 0 : ex.trajectory.steps.size() - 1},
          {"max_actions", ex.max_actions},
          {"trajectory", sim::trajectory_to_json(ex.trajectory, symbols)}};
}

// A stored Verb FSM body's machine.
Result<Vfsm> machine_of(const storage::Model& m, SymbolTable& symbols) {
  auto j = json::parse(m.body, nullptr, false);
  if (!j.is_object() || !j.contains("machine")) {
    return Error{"the stored " + std::string(model_kind_name(m.kind)) + " of verb '" + m.verb + "' cannot be read", ""};
  }
  return Vfsm::from_json(j["machine"], symbols);
}

// A store error about execution `id`, "no execution N" when it does not exist.
Error unknown_execution(const Error& e, std::int64_t id) {
  if (e.code == ErrorCode::kNotFound) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
  return e;
}

// A teaching episode's robot trace as the demonstration it becomes: source
// robot, no label yet, the job's binding, the object tracks of every step
// as its trace ("tracks", what a client would upload) and, as its
// relational form, exactly the states the planner and the validator saw.
// Its scenario reference is episode_scenario_ref.
storage::NewDemonstration episode_demonstration(const storage::ExecutionRecord& rec, const ExecutionRequest& request,
                                                const Execution& ex, const SymbolTable& symbols) {
  storage::NewDemonstration d;
  d.source = storage::Source::kRobot;
  d.binding = request.binding;
  std::sort(d.binding.begin(), d.binding.end());
  d.trace_format = "tracks";
  d.trace_json = json{{"tracks", sim::tracks_to_json(ex.trajectory.tracks())}}.dump();
  d.relational = relational_of(ex.trajectory.states(), symbols);
  d.scenario = episode_scenario_ref(rec.scenario_id, rec.index);
  return d;
}

}  // namespace

std::string episode_scenario_ref(std::int64_t scenario_set, std::int32_t index) {
  return "scenarios/" + std::to_string(scenario_set) + "#" + std::to_string(index);
}

// ---------------------------------------------------------------- request

json ExecutionRequest::to_json() const {
  return {{"binding", binding_json(binding)}, {"planner", planner_name(planner)}, {"iterations", iterations},
          {"seed", seed},     {"max_actions", max_actions ? json(*max_actions) : json(nullptr)},
          {"threads", threads}, {"model_change", model_change}};
}

std::optional<ExecutionRequest> ExecutionRequest::from_json(const std::string& text) {
  auto j = json::parse(text, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  ExecutionRequest r;
  try {
    for (const auto& [role, object] : j.at("binding").items()) r.binding.emplace_back(role, object.get<std::string>());
    const auto planner = parse_planner(j.at("planner").get<std::string>());
    if (!planner) return std::nullopt;
    r.planner = *planner;
    r.iterations = j.at("iterations").get<std::int32_t>();
    r.seed = j.at("seed").get<std::uint64_t>();
    // null or absent: the scene's horizon (every job stored before the
    // scene-derived horizon has a number).
    if (j.contains("max_actions") && !j.at("max_actions").is_null()) r.max_actions = j.at("max_actions").get<std::int32_t>();
    r.threads = j.at("threads").get<std::int32_t>();
    r.model_change = j.value("model_change", std::int64_t{0});  // absent in jobs stored before #16
  } catch (const json::exception&) {
    return std::nullopt;
  }
  return r;
}

// ---------------------------------------------------------------- jobs

struct Executions::Job {
  enum class State { kQueued, kRunning, kDone };
  std::int64_t id = 0;
  std::shared_ptr<EventLog> log = std::make_shared<EventLog>();
  State state = State::kQueued;  // under mu_
  bool interrupt = false;        // under mu_: the cancel comes from shutdown()
  std::atomic<bool> cancel{false};
  std::atomic<bool> lost{false};  // its lease was found taken by another worker
  std::atomic<std::int32_t> actions{0};
  std::atomic<std::int32_t> max_actions{0};  // the horizon, once the job runs (0: not known yet)

  // Stopped by shutdown(), to run again; a job a client already cancelled
  // stays cancelled. Under mu_.
  void stop_for_shutdown() {
    if (cancel.load()) return;
    interrupt = true;
    cancel.store(true);
  }
};

namespace {

// host:pid:random:n, unique among the processes of one database, also
// across container restarts (instance_id.h).
std::string make_worker_id() {
  static std::atomic<int> instances{0};
  return instance_id(':') + ":" + std::to_string(instances.fetch_add(1) + 1);
}

// The event that opens an attempt.
json started_event(const storage::ExecutionRecord& rec) {
  return {{"execution", rec.id}, {"attempt", rec.attempts}, {"started_at", rec.started_at.value_or("")}};
}

bool final_status(storage::JobStatus s) {
  return s == storage::JobStatus::kSucceeded || s == storage::JobStatus::kFailed || s == storage::JobStatus::kCancelled;
}

}  // namespace

Executions::Executions(storage::Store& store, ExecutionOptions options, Trainer* trainer)
    : store_(store), options_(options), trainer_(trainer), worker_id_(make_worker_id()) {}

Executions::~Executions() { shutdown(); }


std::shared_ptr<Executions::Job> Executions::job_locked(std::int64_t id) {
  auto& j = jobs_[id];
  if (!j) {
    j = std::make_shared<Job>();
    j->id = id;
  }
  return j;
}

void Executions::publish(const std::shared_ptr<Job>& job, const std::string& event, const json& data) {
  if (!options_.shared_store) {
    job->log->append(event, data);
    return;
  }
  // A lost event (the database unreachable) leaves a gap readers skip; the
  // record still has the outcome.
  (void)store_.append_execution_event(job->id, event,
                                      data.dump(-1, ' ', false, json::error_handler_t::replace));
}

storage::ExecutionEventData Executions::stored_status_event() const {
  return [this](const storage::ExecutionRecord& rec) {
    return describe(rec).dump(-1, ' ', false, json::error_handler_t::replace);
  };
}

void Executions::retire(const std::shared_ptr<Job>& job) {
  finished_count_.fetch_add(1);
  if (options_.shared_store) {
    // The events live in the store: bound them there, every 16 job ends of
    // this process (the kept jobs are the most recently finished ones).
    {
      std::lock_guard lock(mu_);
      jobs_.erase(job->id);
    }
    if (finished_count_.load() % 16 == 0) {
      (void)store_.trim_execution_events(static_cast<std::int64_t>(options_.kept_logs));
    }
    return;
  }
  const std::size_t bytes = job->log->bytes();  // closed: final
  std::lock_guard lock(mu_);
  finished_.push_back({job->id, bytes});
  kept_bytes_ += bytes;
  while (!finished_.empty() && (finished_.size() > options_.kept_logs || kept_bytes_ > options_.kept_log_bytes)) {
    jobs_.erase(finished_.front().id);
    kept_bytes_ -= finished_.front().bytes;
    finished_.pop_front();
  }
}

bool Executions::ours_locked(std::int64_t id) const {
  return requeued_.count(id) || (first_submitted_ && id >= *first_submitted_);
}

Status Executions::start() {
  sim::init_physics();  // Box2D's lazy static tables, before any worker exists
  std::vector<std::int64_t> ids;
  if (!options_.shared_store) {
    // One process owns the file: whatever ran when it stopped runs again now.
    auto requeued = store_.requeue_executions();
    if (!requeued) return Error{requeued.error().code, "cannot re-queue execution jobs: " + requeued.error().message};
    ids = std::move(requeued).value();
  } else if (auto ping = store_.count_waiting_executions(); !ping) {
    return Error{ping.error().code, "cannot read the execution jobs: " + ping.error().message};
  }
  std::lock_guard lock(mu_);
  if (started_) return Status::Ok();
  for (auto id : ids) {
    if (jobs_.count(id)) continue;  // submitted before start()
    auto job = job_locked(id);
    requeued_.insert(id);
    job->log->append("queued", {{"execution", id}, {"status", "queued"}, {"requeued", true}});
  }
  ++submitted_;
  started_ = true;
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { worker_loop(); });
  if (options_.workers > 0) keeper_ = std::thread([this] { keeper_loop(); });
  return Status::Ok();
}

void Executions::shutdown() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    for (auto& [id, job] : jobs_)
      if (job->state == Job::State::kRunning) job->stop_for_shutdown();
  }
  cv_.notify_all();
  for (auto& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
  if (keeper_.joinable()) keeper_.join();
  wake_readers();
}

void Executions::wake_readers() {
  std::lock_guard lock(mu_);
  for (auto& [id, job] : jobs_) job->log->wake();
}

std::size_t Executions::queued() const {
  auto n = store_.count_waiting_executions();
  return n ? static_cast<std::size_t>(*n) : 0;
}

int Executions::running() const {
  std::lock_guard lock(mu_);
  return running_;
}

std::size_t Executions::kept_logs() const {
  std::lock_guard lock(mu_);
  return finished_.size();
}

std::size_t Executions::kept_log_bytes() const {
  std::lock_guard lock(mu_);
  return kept_bytes_;
}

Result<storage::ExecutionRecord> Executions::submit(const storage::NewExecution& job) {
  std::lock_guard lock(mu_);
  if (stopping_) {
    return Error{ErrorCode::kUnavailable, "the server is shutting down; submit the execution again later", kShuttingDown};
  }
  auto waiting = store_.count_waiting_executions();
  if (!waiting) return waiting.error();
  if (static_cast<std::size_t>(*waiting) >= options_.queue_capacity) {
    return Error{ErrorCode::kUnavailable,
                 "the execution queue is full (" + std::to_string(options_.queue_capacity) + " jobs wait for " +
                     (options_.shared_store ? std::string("the workers")
                                            : std::to_string(options_.workers) + " worker(s)") +
                     "); retry after a job has finished",
                 kQueueFull};
  }
  auto rec = store_.create_execution(job);
  if (!rec) return rec.error();
  if (!first_submitted_) first_submitted_ = rec->id;
  const json queued{{"execution", rec->id}, {"status", "queued"}, {"position", *waiting + 1}};
  if (options_.shared_store) {
    (void)store_.append_execution_event(rec->id, "queued", queued.dump());
  } else {
    job_locked(rec->id)->log->append("queued", queued);
  }
  ++submitted_;
  cv_.notify_all();  // the keeper waits on it too
  return std::move(rec).value();
}

Result<json> Executions::cancel(std::int64_t id) {
  auto rec = store_.request_cancel(id);
  if (!rec) return unknown_execution(rec.error(), id);
  std::shared_ptr<Job> local;
  {
    std::lock_guard lock(mu_);
    auto it = jobs_.find(id);
    if (it != jobs_.end()) local = it->second;
    if (local && rec->status == storage::JobStatus::kRunning) {
      local->cancel.store(true);  // run here: it stops now, not at the next poll
    } else if (local && local->state == Job::State::kQueued) {
      local->state = Job::State::kDone;
    } else {
      local.reset();
    }
  }
  json j = describe(*rec);
  if (rec->status == storage::JobStatus::kRunning) {
    j["cancel_requested"] = true;
    return j;
  }
  // It was waiting: cancelled at once, by this call.
  if (local) {
    publish(local, "cancelled", j);
    local->log->close();
    retire(local);
  } else if (options_.shared_store) {
    (void)store_.append_execution_event(id, "cancelled", j.dump(-1, ' ', false, json::error_handler_t::replace));
  }
  return j;
}

json Executions::describe(const storage::ExecutionRecord& rec) const {
  const auto req = ExecutionRequest::from_json(rec.request_json);
  const json result = parse_or_null(rec.result_json);
  std::int32_t actions = 0;
  // The horizon: the request's, else the one the job ran with (a job that
  // has not started yet has none: null).
  json max_actions = req && req->max_actions ? json(*req->max_actions) : json(nullptr);
  if (result.is_object()) {
    actions = result.value("actions", 0);
    if (max_actions.is_null() && result.contains("max_actions")) max_actions = result["max_actions"];
  } else if (rec.status == storage::JobStatus::kRunning) {
    // Only for a running job: the status events of other records are made
    // inside a store write (stored_status_event), which must not wait for
    // mu_ (submit holds it across store calls).
    std::lock_guard lock(mu_);
    auto it = jobs_.find(rec.id);
    if (it != jobs_.end()) {
      actions = it->second->actions.load();
      if (max_actions.is_null() && it->second->max_actions.load() > 0) max_actions = it->second->max_actions.load();
    }
  }
  auto from_result = [&](const char* k) { return result.is_object() && result.contains(k) ? result[k] : json(nullptr); };
  json j{{"id", rec.id},
         {"verb", rec.verb},
         {"scenario", rec.scenario_id},
         {"index", rec.index},
         {"binding", req ? binding_json(req->binding) : json(nullptr)},
         {"planner", req ? json(planner_name(req->planner)) : json(nullptr)},
         {"iterations", req ? json(req->iterations) : json(nullptr)},
         {"seed", req ? json(req->seed) : json(nullptr)},
         {"threads", req ? json(req->threads) : json(nullptr)},
         {"status", storage::job_status_name(rec.status)},
         {"attempts", rec.attempts},
         {"max_actions", max_actions},
         {"progress", {{"actions", actions}, {"max_actions", max_actions}}},
         {"label", from_result("label")},
         {"decided_step", from_result("decided_step")},
         {"accepted", from_result("accepted")},
         {"violated", from_result("violated")},
         {"planning_seconds", from_result("planning_seconds")},
         {"simulations", from_result("simulations")},
         {"model_version", rec.model_version ? json(*rec.model_version) : json(nullptr)},
         {"error", opt_json(rec.error)},
         {"created_at", rec.created_at},
         {"started_at", opt_json(rec.started_at)},
         {"finished_at", opt_json(rec.finished_at)},
         {"events_url", "/v1/executions/" + std::to_string(rec.id) + "/events"},
         {"episode", rec.episode}};
  if (rec.episode) j["demonstration"] = rec.demonstration_id ? json(*rec.demonstration_id) : json(nullptr);
  if (rec.status == storage::JobStatus::kRunning) {
    j["worker"] = opt_json(rec.worker);
    if (rec.cancel_requested) j["cancel_requested"] = true;
  }
  if (result.is_object() && result.contains("trajectory")) j["trajectory"] = result["trajectory"];
  return j;
}

std::shared_ptr<EventLog> Executions::log_of_record(const storage::ExecutionRecord& rec) const {
  auto log = std::make_shared<EventLog>();
  log->append("queued", {{"execution", rec.id}, {"status", "queued"}});
  if (rec.started_at) log->append("started", {{"execution", rec.id}, {"attempt", rec.attempts}, {"started_at", *rec.started_at}});
  if (rec.status != storage::JobStatus::kQueued && rec.status != storage::JobStatus::kRunning) {
    log->append(std::string(storage::job_status_name(rec.status)), describe(rec));
    log->close();
  }
  return log;
}

Result<Executions::EventReader> Executions::events(std::int64_t id) {
  auto local_reader = [](std::shared_ptr<EventLog> log) -> EventReader {
    return [log](std::int64_t* after, std::chrono::milliseconds wait, bool* finished) {
      return log->next(after, wait, finished);
    };
  };
  bool ours = false;
  if (!options_.shared_store) {
    std::lock_guard lock(mu_);
    auto it = jobs_.find(id);
    if (it != jobs_.end()) return local_reader(it->second->log);
    ours = ours_locked(id);
  }
  auto rec = store_.get_execution(id);
  if (!rec) return unknown_execution(rec.error(), id);
  if (options_.shared_store) return stored_events(id);
  if (ours) {
    return Error{ErrorCode::kNotFound,
                 "the events of execution " + std::to_string(id) + " were evicted: the server keeps the logs of the last " +
                     std::to_string(options_.kept_logs) + " finished executions (--kept-execution-logs), " +
                     std::to_string(options_.kept_log_bytes) + " bytes at most (--kept-execution-log-bytes); " +
                     "GET /v1/executions/" + std::to_string(id) + " has its outcome",
                 kLogEvicted};
  }
  // A job of an earlier run: its story from the record.
  return local_reader(log_of_record(*rec));
}

Executions::EventReader Executions::stored_events(std::int64_t id) {
  // The reader's state across calls: whether the final event was read, and
  // since when the record has been final without it (its worker stores the
  // outcome, then the final event: a short grace, then it is rebuilt).
  struct State {
    bool done = false;
    std::optional<Clock::time_point> final_since;
    std::shared_ptr<EventLog> rebuilt;  // the story from the record, when no event is stored
  };
  auto state = std::make_shared<State>();
  return [this, id, state](std::int64_t* after, std::chrono::milliseconds wait, bool* finished) -> std::string {
    *finished = false;
    if (state->rebuilt) return state->rebuilt->next(after, std::chrono::milliseconds(0), finished);
    if (state->done) {
      *finished = true;
      return "";
    }
    const auto deadline = Clock::now() + wait;
    for (;;) {
      auto events = store_.execution_events(id, *after, 256);
      if (events && !events->empty()) {
        std::string text;
        for (const auto& e : *events) {
          auto data = json::parse(e.data, nullptr, false);
          text += sse_text(e.id, e.event, data.is_discarded() ? json(nullptr) : data);
          *after = e.id;
          if (e.event == "succeeded" || e.event == "failed" || e.event == "cancelled") state->done = true;
        }
        return text;
      }
      auto rec = store_.get_execution(id);
      if (!rec) {  // deleted with its verb
        *finished = true;
        return "";
      }
      if (final_status(rec->status)) {
        if (!state->final_since) state->final_since = Clock::now();
        const bool none_stored = *after == 0;
        if (none_stored || Clock::now() - *state->final_since > std::chrono::seconds(2)) {
          if (none_stored) {  // trimmed, or from before events were stored
            state->rebuilt = log_of_record(*rec);
            return state->rebuilt->next(after, std::chrono::milliseconds(0), finished);
          }
          // The final event was lost (its worker could not store it): the record's.
          state->done = true;
          *finished = true;
          const std::int64_t next = *after + 1;
          *after = next;
          return sse_text(next, std::string(storage::job_status_name(rec->status)), describe(*rec));
        }
      }
      if (Clock::now() >= deadline) return "";
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  };
}

void Executions::hand_back_orphans(const std::set<std::int64_t>& held_not_running) {
  // A row this worker holds that no thread of it runs: its outcome could not
  // be stored (the database failed then), or a claim is being registered
  // right now. Held so at two renewals in a row, it is handed back (queued,
  // attempts + 1) instead of being renewed for ever.
  std::set<std::int64_t> still;
  {
    std::lock_guard lock(mu_);
    for (auto id : held_not_running) {
      auto it = jobs_.find(id);
      if (it != jobs_.end() && it->second->state == Job::State::kRunning) continue;
      if (orphan_suspects_.count(id)) {
        still.insert(id);
      } else {
        orphan_suspects_.insert(id);
      }
    }
    for (auto it = orphan_suspects_.begin(); it != orphan_suspects_.end();)
      it = held_not_running.count(*it) && !still.count(*it) ? std::next(it) : orphan_suspects_.erase(it);
  }
  for (auto id : still) {
    storage::ExecutionUpdate back;
    back.status = storage::JobStatus::kQueued;
    back.worker = worker_id_;
    back.event = stored_status_event();  // "queued", in the hand-back's transaction
    if (!store_.update_execution(id, back)) {
      // Tried again at the next renewal that still finds it held here.
      std::lock_guard lock(mu_);
      orphan_suspects_.insert(id);
    }
  }
}

void Executions::keeper_loop() {
  auto next_renewal = Clock::now() + options_.renew_every;
  for (;;) {
    {
      std::unique_lock lock(mu_);
      cv_.wait_for(lock, options_.poll, [this] { return stopping_ && running_ == 0; });
      if (stopping_ && running_ == 0) return;
    }
    // The jobs running here now: the renewal below must still find them.
    std::vector<std::shared_ptr<Job>> running;
    {
      std::lock_guard lock(mu_);
      for (auto& [id, job] : jobs_)
        if (job->state == Job::State::kRunning) running.push_back(job);
    }
    if (running.empty()) {
      next_renewal = Clock::now() + options_.renew_every;
      continue;
    }
    if (Clock::now() >= next_renewal) {
      next_renewal = Clock::now() + options_.renew_every;
      auto held = store_.renew_leases(worker_id_, options_.lease);
      if (!held) {
        renewals_failed_.fetch_add(1);
        continue;
      }
      std::set<std::int64_t> ours;
      std::set<std::int64_t> orphans;
      for (const auto& h : *held) {
        ours.insert(h.id);
        bool local = false;
        for (auto& job : running)
          if (job->id == h.id) {
            local = true;
            if (h.cancel_requested) job->cancel.store(true);
          }
        if (!local) orphans.insert(h.id);
      }
      if (options_.shared_store) hand_back_orphans(orphans);  // one process: a crash's rows are queued at start
      for (auto& job : running) {
        if (ours.count(job->id)) continue;
        std::lock_guard lock(mu_);
        if (job->state != Job::State::kRunning) continue;  // it ended meanwhile
        job->lost.store(true);   // another worker has it: stop; its outcome would be refused
        job->cancel.store(true);
      }
    } else if (options_.shared_store) {
      // A cancel made through another process reaches this one here.
      auto asked = store_.cancel_requests(worker_id_);
      if (!asked) continue;
      for (auto id : *asked)
        for (auto& job : running)
          if (job->id == id) job->cancel.store(true);
    }
  }
}

void Executions::worker_loop() {
  std::uint64_t seen = 0;  // submitted_ at this worker's last empty claim
  bool first = true;
  for (;;) {
    {
      std::unique_lock lock(mu_);
      auto ready = [&] { return stopping_ || first || submitted_ != seen; };
      if (options_.shared_store) {
        cv_.wait_for(lock, options_.poll, ready);  // other processes submit too
      } else {
        cv_.wait(lock, ready);
      }
      if (stopping_) return;  // queued jobs stay queued in the store
      first = false;
      seen = submitted_;
    }
    // On a shared store the claim stores the "started" event itself.
    storage::Store::StartedEvent started;
    if (options_.shared_store) {
      started = [](const storage::ExecutionRecord& rec) {
        return started_event(rec).dump(-1, ' ', false, json::error_handler_t::replace);
      };
    }
    auto claim = store_.claim_execution(worker_id_, options_.lease, started);
    if (!claim || !*claim) {
      if (!claim) {  // the store is unreachable: try again after a poll
        std::unique_lock lock(mu_);
        cv_.wait_for(lock, options_.poll, [this] { return stopping_; });
        first = true;
      } else if (!options_.shared_store) {
        close_vanished();
      }
      continue;
    }
    first = true;  // there may be more: claim again before waiting
    claimed_.fetch_add(1);
    std::shared_ptr<Job> job;
    {
      std::lock_guard lock(mu_);
      job = job_locked((*claim)->id);
      if (job->state == Job::State::kDone) {
        // A row this process ended but could not store the outcome of,
        // claimed again after its lease ran out: the new attempt gets a
        // log of its own, and the old one is no longer kept.
        for (auto it = finished_.begin(); it != finished_.end(); ++it) {
          if (it->id != job->id) continue;
          kept_bytes_ -= it->bytes;
          finished_.erase(it);
          break;
        }
        jobs_.erase(job->id);
        job = job_locked((*claim)->id);
      }
      job->state = Job::State::kRunning;
      if ((*claim)->cancel_requested) job->cancel.store(true);
      // Claimed while shutdown() stopped the jobs running then: this one
      // stops too (handed back, or left for the next start) instead of
      // holding the shutdown up until it ends.
      if (stopping_) job->stop_for_shutdown();
      ++running_;
    }
    // No exception may end a worker: one from a job (a bug, or memory
    // running out) fails that job, and the worker takes the next.
    std::string thrown;
    try {
      run(job, **claim);
    } catch (const std::exception& e) {
      thrown = e.what();
    } catch (...) {
      thrown = "unknown exception";
    }
    if (!thrown.empty()) fail_thrown(job, thrown);
    // The job's planner memory is freed by now; without this its pages stay
    // resident in this thread's malloc arena (heap_trim.h).
    job.reset();
    release_free_heap();
  }
}

void Executions::close_vanished() {
  std::vector<std::shared_ptr<Job>> queued;
  {
    std::lock_guard lock(mu_);
    for (auto& [id, job] : jobs_)
      if (job->state == Job::State::kQueued) queued.push_back(job);
  }
  for (auto& job : queued) {
    auto rec = store_.get_execution(job->id);
    if (rec || rec.error().code != ErrorCode::kNotFound) continue;
    {
      std::lock_guard lock(mu_);
      if (job->state != Job::State::kQueued) continue;
      job->state = Job::State::kDone;
    }
    // Deleted with its verb while it waited: its readers are told so.
    job->log->append("failed", {{"execution", job->id}, {"status", "failed"}, {"error", rec.error().message}});
    job->log->close();
    retire(job);
  }
}

void Executions::fail_thrown(const std::shared_ptr<Job>& job, const std::string& what) noexcept {
  try {
    {
      std::lock_guard lock(mu_);
      if (job->state == Job::State::kDone) return;  // it was finished before the exception
    }
    finish(job, {storage::JobStatus::kFailed, std::nullopt, "internal error: " + what, std::nullopt});
  } catch (...) {
    // Storing the failure failed too: the job stays running in the store;
    // the keeper hands it back (hand_back_orphans), or the next start
    // queues it again, as after a crash.
  }
}

void Executions::finish(const std::shared_ptr<Job>& job, const storage::ExecutionUpdate& given,
                        const storage::NewDemonstration* robot_trace) {
  storage::ExecutionUpdate update = given;
  update.worker = worker_id_;  // refused unless this worker still holds the job
  if (options_.shared_store) update.event = stored_status_event();
  auto rec = robot_trace ? store_.finish_episode(job->id, update, *robot_trace) : store_.update_execution(job->id, update);
  {
    // Done before the final event is published: a client that has read it
    // and cancels is told the job is finished (409), not that it will stop.
    std::lock_guard lock(mu_);
    job->state = Job::State::kDone;
    --running_;
  }
  cv_.notify_all();  // the keeper waits for the last running job at shutdown
  if (rec) {
    // A job handed back (queued again) tells its readers so; another
    // attempt's events follow. A shared store has it already, from the write.
    if (!options_.shared_store) publish(job, std::string(storage::job_status_name(rec->status)), describe(*rec));
  } else if (rec.error().code == ErrorCode::kConflict && rec.error().where == "worker") {
    job->lost.store(true);  // another worker runs it now: its events and outcome are the job's
  } else if (options_.shared_store && rec.error().code == ErrorCode::kUnavailable) {
    // The database failed for now: the row stays running and the keeper
    // hands it back (hand_back_orphans), so the job runs again. No final
    // event: its readers would stop at it, and the job is not over.
  } else {
    const std::string why = "the job's outcome could not be stored: " + rec.error().message;
    if (options_.shared_store) {
      // A refusal that would come again at every attempt: the job fails
      // with it (if this write fails too, the keeper hands the row back).
      storage::ExecutionUpdate failed{storage::JobStatus::kFailed, std::nullopt, why, std::nullopt};
      failed.worker = worker_id_;
      failed.event = stored_status_event();
      (void)store_.update_execution(job->id, failed);
    } else {
      publish(job, "failed", {{"execution", job->id}, {"status", "failed"}, {"error", why}});
    }
  }
  job->log->close();
  retire(job);
}

storage::JobStatus Executions::stopped_status(const std::shared_ptr<Job>& job) {
  std::lock_guard lock(mu_);
  if (!job->interrupt) return storage::JobStatus::kCancelled;
  // Stopped by shutdown(): handed back for any worker (shared store), or
  // left for this server's next start.
  return options_.shared_store ? storage::JobStatus::kQueued : storage::JobStatus::kInterrupted;
}

bool Executions::wait_for_model(const std::shared_ptr<Job>& job, const storage::ExecutionRecord& rec,
                                std::int64_t change, std::string* why) {
  if (change <= 0 || (!trainer_ && !options_.shared_store)) return true;
  auto verb = store_.find_verb(rec.verb);
  if (!verb) {
    *why = "verb '" + rec.verb + "': " + verb.error().message;
    return false;
  }
  if (verb->trained_through >= change) return true;
  publish(job, "progress", {{"execution", job->id},
                            {"actions", 0},
                            {"waiting", "waiting-for-model"},
                            {"model_change", change},
                            {"trained_through", verb->trained_through}});
  if (!trainer_) {
    // A worker process: the trainer of a `serve` process stores the
    // models; the verb's trained_through says when they include `change`.
    for (;;) {
      {
        std::unique_lock lock(mu_);
        cv_.wait_for(lock, options_.poll, [&] { return job->cancel.load(); });
      }
      if (job->cancel.load()) {
        finish(job, {stopped_status(job), std::nullopt, std::nullopt, std::nullopt});
        return false;
      }
      auto now = store_.find_verb(rec.verb);
      if (!now) {
        *why = now.error().code == ErrorCode::kNotFound
                   ? "verb '" + rec.verb + "' was deleted while the job waited for its model"
                   : "verb '" + rec.verb + "': " + now.error().message;
        return false;
      }
      if (now->trained_through >= change) return true;
    }
  }
  // In slices, so that a stop of the trainer (which ends every wait) is
  // noticed and a job is not left spinning.
  while (!trainer_->wait(verb->id, change, Clock::now() + std::chrono::seconds(1), &job->cancel)) {
    if (job->cancel.load()) {
      finish(job, {stopped_status(job), std::nullopt, std::nullopt, std::nullopt});
      return false;
    }
    if (trainer_->stopped()) {
      // Shutting down: runs again (handed back with a shared store, at the next start otherwise).
      finish(job, {options_.shared_store ? storage::JobStatus::kQueued : storage::JobStatus::kInterrupted,
                   std::nullopt, std::nullopt, std::nullopt});
      return false;
    }
    if (trainer_->gone(verb->id)) {
      *why = "verb '" + rec.verb + "' was deleted while the job waited for its model";
      return false;
    }
    if (options_.shared_store) {
      // Another replica's trainer may be the one that builds it.
      auto now = store_.find_verb(rec.verb);
      if (now && now->trained_through >= change) return true;
    }
  }
  return true;
}

void Executions::run(const std::shared_ptr<Job>& job, const storage::ExecutionRecord& claimed) {
  using storage::JobStatus;
  const std::int64_t id = job->id;
  auto fail = [&](const std::string& why, std::optional<std::int64_t> version = std::nullopt) {
    finish(job, {JobStatus::kFailed, std::nullopt, why, version});
  };
  const storage::ExecutionRecord* rec = &claimed;
  if (!options_.shared_store) publish(job, "started", started_event(*rec));  // shared: stored by the claim
  if (options_.max_attempts > 0 && rec->attempts > options_.max_attempts) {
    return fail("gave up after " + std::to_string(options_.max_attempts) +
                " attempts: each ended without an outcome (its process was killed, crashed or stopped, or the "
                "database failed as it ended); "
                "submit the job again to retry it");
  }
  const auto request = ExecutionRequest::from_json(rec->request_json);
  if (!request) return fail("the stored request of this job cannot be read");
  if (std::string why; !wait_for_model(job, *rec, request->model_change, &why)) {
    if (!why.empty()) fail(why);
    return;
  }

  // The scenario.
  auto set = store_.get_scenario_set(rec->scenario_id, true);
  if (!set) return fail("scenario set " + std::to_string(rec->scenario_id) + ": " + set.error().message);
  const auto list = json::parse(set->scenarios_json.value_or("[]"), nullptr, false);
  if (!list.is_array() || rec->index < 0 || static_cast<std::size_t>(rec->index) >= list.size()) {
    return fail("scenario set " + std::to_string(rec->scenario_id) + " has no scenario " + std::to_string(rec->index));
  }
  auto scenario = sim::scenario_from_json(list[static_cast<std::size_t>(rec->index)]);
  if (!scenario) return fail("the stored scenario cannot be read: " + scenario.error().describe());

  // The model: the stored Verb FSMs, or the ML model fitted now.
  SymbolTable symbols;
  // A teaching episode may start from nothing: its first robot has an
  // empty model (version 0), as in the paper's protocol.
  auto pos = store_.get_model(rec->verb, ModelKind::kVfsmPositive);
  if (!pos && !(rec->episode && pos.error().code == ErrorCode::kNotFound)) {
    return fail("verb '" + rec->verb + "' has no Verb FSM any more (no success demonstration)");
  }
  auto neg = store_.get_model(rec->verb, ModelKind::kVfsmNegative);
  const std::int64_t pos_version = pos ? pos->version : 0;
  std::int64_t version = pos_version + (neg ? neg->version : 0);
  std::optional<Vfsm> positive, negative;
  std::optional<MlModel> ml;
  if (request->planner == PlannerKind::kMl) {
    auto traces = store_.training_traces(rec->verb);
    if (!traces) return fail("cannot read the success demonstrations: " + traces.error().message);
    std::vector<Pmts> successes;
    for (const auto& [demo_id, trace] : *traces) successes.push_back(pmts_of(trace, symbols));
    if (successes.empty() && !rec->episode) {
      return fail("verb '" + rec->verb + "' has no success demonstration to fit the ML model on");
    }
    ml = MlModel::fit(successes);
    version = pos_version;  // the ML model is fitted on the positive machine's training set
  } else if (!pos) {
    positive = Vfsm();
  } else {
    auto p = machine_of(*pos, symbols);
    if (!p) return fail(p.error().describe());
    positive = std::move(p).value();
    if (neg) {
      auto n = machine_of(*neg, symbols);
      if (!n) return fail(n.error().describe());
      negative = std::move(n).value();
    }
  }

  const auto t0 = Clock::now();
  std::optional<std::string> last_action;
  std::vector<sim::ObjectState> last_objects;  // the poses after the last action, one per scenario object
  auto progress = [&](std::int32_t done, std::int32_t max) {
    job->actions.store(done);
    json poses = json::array();
    for (std::size_t i = 0; i < last_objects.size() && i < scenario->objects.size(); ++i) {
      const sim::ObjectState& o = last_objects[i];
      poses.push_back({{"name", scenario->objects[i].name}, {"x", o.x}, {"y", o.y}, {"heading", o.heading}});
    }
    publish(job, "progress", {{"execution", id},
                                  {"actions", done},
                                  {"max_actions", max},
                                  {"action", last_action ? json(*last_action) : json(nullptr)},
                                  {"objects", std::move(poses)},
                                  {"planning_seconds", std::chrono::duration<double>(Clock::now() - t0).count()}});
  };
  PlannerOptions options;
  options.planner = ml ? PlannerKind::kMl : PlannerKind::kUct;
  // The request's horizon, else the scene's (resolved here, so that the job
  // reports it from its first progress event on).
  if (request->max_actions) {
    options.max_actions = request->max_actions;
  } else {
    auto h = sim::scene_horizon(*scenario, rec->verb, request->binding);
    if (!h) return fail(h.error().describe(), version);
    options.max_actions = h->max_actions;
  }
  job->max_actions.store(*options.max_actions);
  options.ml.threads = request->threads;
  options.ml.on_step = [&](const sim::TrajectoryStep& step) {
    last_action = step.action.str();
    last_objects = step.objects;
  };
  options.uct.uct.iterations = request->iterations;
  options.uct.uct.seed = request->seed;
  options.uct.uct.threads = request->threads;
  options.uct.on_step = options.ml.on_step;
  const VerbModels models{positive ? &*positive : nullptr, negative ? &*negative : nullptr, ml ? &*ml : nullptr};
  auto ex = execute_verb(*scenario, rec->verb, request->binding, models, symbols, options, &job->cancel, progress);
  if (!ex) return fail(ex.error().describe(), version);

  if (const auto stopped = stopped_status(job); ex->cancelled && stopped != JobStatus::kCancelled) {
    // Runs again (another worker, or the next start): keep no partial outcome.
    finish(job, {stopped, std::nullopt, std::nullopt, version});
    return;
  }
  const bool labelled = sim::find_verb(rec->verb) != nullptr;
  const storage::ExecutionUpdate update{ex->cancelled ? JobStatus::kCancelled : JobStatus::kSucceeded,
                                        result_json(*ex, labelled, symbols).dump(), std::nullopt, version};
  std::optional<storage::NewDemonstration> robot_trace;
  if (rec->episode && !ex->cancelled) robot_trace = episode_demonstration(*rec, *request, *ex, symbols);
  finish(job, update, robot_trace ? &*robot_trace : nullptr);
}

}  // namespace verbd::jobs
