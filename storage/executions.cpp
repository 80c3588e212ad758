// SqliteStore: execution jobs (the `executions` table), the job queue of
// the planner workers — claimed with leases (milliseconds since the epoch
// in lease_until), cancel requests on the row, and the jobs' stored events
// (execution_events). Writes are job-only (they change no model) except
// finish_episode, which stores a robot trace as a demonstration.
#include <algorithm>
#include <chrono>

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

// The job's next event (a write's transaction serializes the ids).
Result<std::int64_t> insert_event(SqliteDb& db, std::int64_t id, const std::string& event, const std::string& data) {
  auto q = db.query(
      "INSERT INTO execution_events(execution_id, id, event, data) "
      "SELECT e.id, coalesce((SELECT max(x.id) FROM execution_events x WHERE x.execution_id = e.id), 0) + 1, "
      "?2, ?3 FROM executions e WHERE e.id = ?1 RETURNING id");
  q.bind(1, id).bind(2, event).bind(3, data);
  if (!q.step()) {
    if (q.error()) return from_query(q, "storing an execution event");
    return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
  }
  const std::int64_t seq = q.int64(0);
  while (q.step()) {
  }
  return seq;
}

constexpr const char* kExecutionColumns =
    "e.id, v.name, e.scenario_id, e.scenario_index, e.request, e.status, e.attempts, e.result, e.error, "
    "e.model_version, e.created_at, e.started_at, e.finished_at, e.episode, e.demonstration_id, e.worker, e.cancel_requested";

ExecutionRecord execution_from_row(const Query& q) {
  ExecutionRecord e;
  e.id = q.int64(0);
  e.verb = q.text(1);
  e.scenario_id = q.int64(2);
  e.index = static_cast<std::int32_t>(q.int64(3));
  e.request_json = q.text(4);
  e.status = parse_job_status(q.text(5)).value_or(JobStatus::kFailed);
  e.attempts = static_cast<std::int32_t>(q.int64(6));
  e.result_json = opt_text(q, 7);
  e.error = opt_text(q, 8);
  if (!q.is_null(9)) e.model_version = q.int64(9);
  e.created_at = q.text(10);
  e.started_at = opt_text(q, 11);
  e.finished_at = opt_text(q, 12);
  e.episode = q.int64(13) != 0;
  if (!q.is_null(14)) e.demonstration_id = q.int64(14);
  e.worker = opt_text(q, 15);
  e.cancel_requested = q.int64(16) != 0;
  return e;
}

// Milliseconds since the epoch, what lease_until holds.
std::int64_t epoch_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool final_status(std::string_view s) { return s == "succeeded" || s == "failed" || s == "cancelled"; }

}  // namespace

std::string_view job_status_name(JobStatus s) {
  switch (s) {
    case JobStatus::kQueued: return "queued";
    case JobStatus::kRunning: return "running";
    case JobStatus::kSucceeded: return "succeeded";
    case JobStatus::kFailed: return "failed";
    case JobStatus::kCancelled: return "cancelled";
    case JobStatus::kInterrupted: return "interrupted";
  }
  return "failed";
}
std::optional<JobStatus> parse_job_status(std::string_view s) {
  for (auto st : kJobStatuses)
    if (job_status_name(st) == s) return st;
  return std::nullopt;
}

Result<ExecutionRecord> SqliteStore::execution_row(SqliteDb& db, std::int64_t id) {
  auto q = db.query(std::string("SELECT ") + kExecutionColumns +
                    " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE e.id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading execution");
    return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
  }
  return execution_from_row(q);
}

Result<ExecutionRecord> SqliteStore::create_execution(const NewExecution& job) {
  return write<Result<ExecutionRecord>>(
      [&](SqliteDb& db) -> Result<ExecutionRecord> {
        auto v = verb_row(db, job.verb);
        if (!v) return v.error();
        auto s = db.query("SELECT count FROM scenarios WHERE id = ?1");
        s.bind(1, job.scenario_id);
        if (!s.step()) {
          if (s.error()) return from_query(s, "reading scenarios");
          return Error{ErrorCode::kNotFound, "no scenario set " + std::to_string(job.scenario_id), "scenario"};
        }
        if (job.index < 0 || job.index >= s.int64(0)) {
          return Error{ErrorCode::kInvalid,
                            "index " + std::to_string(job.index) + " is out of range: scenario set " +
                                std::to_string(job.scenario_id) + " has " + std::to_string(s.int64(0)) +
                                " scenarios",
                            "index"};
        }
        auto q = db.query(
            "INSERT INTO executions(verb_id, scenario_id, scenario_index, request, status, created_at, episode) "
            "VALUES (?1, ?2, ?3, ?4, 'queued', ?5, ?6)");
        q.bind(1, v->id).bind(2, job.scenario_id).bind(3, std::int64_t{job.index}).bind(4, job.request_json);
        q.bind(5, now_rfc3339()).bind(6, std::int64_t{job.episode ? 1 : 0});
        if (!q.run()) return from_query(q, "storing execution");
        const auto id = db.last_insert_rowid();
        if (job.idempotency) {
          auto c = claim_idempotency(db, *job.idempotency, job.episode ? "episode" : "execution", {id});
          if (!c) return c.error();
        }
        return execution_row(db, id);
      },
      true);
}

Result<ExecutionRecord> SqliteStore::get_execution(std::int64_t id) {
  VERBD_READER(r);
  return execution_row(*r.get(), id);
}

Result<Paged<ExecutionRecord>> SqliteStore::list_executions(const ExecutionFilter& f) {
  VERBD_READER(r);
  std::int64_t verb_id = 0;
  if (f.verb) {
    auto v = verb_row(*r.get(), *f.verb);
    if (!v) return v.error();
    verb_id = v->id;
  }
  auto q = r->query(std::string("SELECT ") + kExecutionColumns +
                    " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE e.id > ?1 AND (?2 = 0 OR e.verb_id = ?2) "
                    "AND (?3 = '' OR e.status = ?3) AND (?5 < 0 OR e.episode = ?5) ORDER BY e.id LIMIT ?4");
  q.bind(1, f.page.after_id).bind(2, verb_id);
  q.bind(3, f.status ? job_status_name(*f.status) : std::string_view(""));  // not a null view: that binds NULL
  q.bind(4, std::int64_t{f.page.size} + 1);
  q.bind(5, std::int64_t{f.episode ? (*f.episode ? 1 : 0) : -1});
  std::vector<ExecutionRecord> rows;
  while (q.step()) rows.push_back(execution_from_row(q));
  if (q.error()) return from_query(q, "listing executions");
  return page_of(std::move(rows), f.page);
}

Result<ExecutionRecord> SqliteStore::update_execution(std::int64_t id, const ExecutionUpdate& u) {
  return write_execution(id, u, nullptr);
}

Result<ExecutionRecord> SqliteStore::finish_episode(std::int64_t id, const ExecutionUpdate& u,
                                                         const NewDemonstration& robot_trace) {
  return write_execution(id, u, &robot_trace);
}

Result<ExecutionRecord> SqliteStore::write_execution(std::int64_t id, const ExecutionUpdate& u,
                                                          const NewDemonstration* robot_trace) {
  return write<Result<ExecutionRecord>>(
      [&](SqliteDb& db) -> Result<ExecutionRecord> {
        const auto now = now_rfc3339();
        if (u.worker) {
          auto own = db.query("SELECT status, worker FROM executions WHERE id = ?1");
          own.bind(1, id);
          if (!own.step()) {
            if (own.error()) return from_query(own, "reading execution");
            return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
          }
          if (own.text(0) != "running" || own.is_null(1) || own.text(1) != *u.worker) {
            return Error{ErrorCode::kConflict,
                         "execution " + std::to_string(id) + " is no longer held by worker " + *u.worker +
                             " (its lease expired and another worker took it, or it ended)",
                         "worker"};
          }
        }
        if (robot_trace) {
          if (robot_trace->label) {
            return Error{ErrorCode::kInvalid, "an episode's robot trace waits for its label", "label"};
          }
          auto e = execution_row(db, id);
          if (!e) return e.error();
          if (!e->episode) {
            return Error{ErrorCode::kInvalid, "execution " + std::to_string(id) + " is not a teaching episode", "id"};
          }
          if (!e->demonstration_id) {  // a re-run after a crash keeps the first one
            auto v = verb_row(db, e->verb, false);
            if (!v) return v.error();
            // Unlabelled (refused above otherwise): it changes no training
            // set, so the verb's change counter stays.
            auto demo_id = insert_demo(db, *v, *robot_trace, 0);
            if (!demo_id) return demo_id.error();
            auto link = db.query("UPDATE executions SET demonstration_id = ?2 WHERE id = ?1");
            link.bind(1, id).bind(2, *demo_id);
            if (!link.run()) return from_query(link, "linking the episode's demonstration");
          }
        }
        if (u.status == JobStatus::kRunning) {
          auto q = db.query(
              "UPDATE executions SET status = 'running', started_at = ?2, finished_at = NULL, result = NULL, "
              "error = NULL WHERE id = ?1");
          q.bind(1, id).bind(2, now);
          if (!q.run()) return from_query(q, "updating execution");
        } else {
          auto q = db.query(
              "UPDATE executions SET status = ?2, result = ?3, error = ?4, "
              "model_version = coalesce(?5, model_version), worker = NULL, lease_until = NULL, "
              // a worker handing a job back: another attempt follows
              "attempts = attempts + CASE WHEN ?2 = 'queued' AND ?7 IS NOT NULL THEN 1 ELSE 0 END, "
              "started_at = CASE WHEN ?2 = 'queued' AND ?7 IS NOT NULL THEN NULL ELSE started_at END, "
              "finished_at = CASE WHEN ?2 = 'queued' THEN NULL ELSE ?6 END WHERE id = ?1");
          q.bind(1, id).bind(2, job_status_name(u.status)).bind_opt(3, u.result_json).bind_opt(4, u.error);
          if (u.model_version) q.bind(5, *u.model_version);
          else q.bind_null(5);
          q.bind(6, now).bind_opt(7, u.worker);
          if (!q.run()) return from_query(q, "updating execution");
        }
        if (db.changes() == 0) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
        auto rec = execution_row(db, id);
        if (rec && u.event) {
          auto ev = insert_event(db, id, std::string(job_status_name(rec->status)), u.event(*rec));
          if (!ev) return ev.error();
        }
        return rec;
      },
      robot_trace == nullptr);  // a stored robot trace is a demonstration: readers must see it
}

Result<std::vector<std::int64_t>> SqliteStore::requeue_executions() {
  return write<Result<std::vector<std::int64_t>>>(
      [&](SqliteDb& db) -> Result<std::vector<std::int64_t>> {
        auto u = db.query(
            "UPDATE executions SET status = 'queued', attempts = attempts + 1, started_at = NULL, "
            "finished_at = NULL, result = NULL, error = NULL, worker = NULL, lease_until = NULL "
            "WHERE status IN ('running', 'interrupted')");
        if (!u.run()) return from_query(u, "re-queueing executions");
        auto q = db.query("SELECT id FROM executions WHERE status = 'queued' ORDER BY id");
        std::vector<std::int64_t> ids;
        while (q.step()) ids.push_back(q.int64(0));
        if (q.error()) return from_query(q, "listing queued executions");
        return ids;
      },
      true);
}

// ---------------------------------------------------------------- workers

Result<std::optional<ExecutionRecord>> SqliteStore::claim_execution(const std::string& worker,
                                                                    std::chrono::milliseconds lease,
                                                                    const StartedEvent& started) {
  return write<Result<std::optional<ExecutionRecord>>>(
      [&](SqliteDb& db) -> Result<std::optional<ExecutionRecord>> {
        const std::int64_t now = epoch_ms();
        // The oldest of each kind, each from the (status, id) index.
        std::optional<std::int64_t> id;
        for (const char* sql :
             {"SELECT id FROM executions WHERE status = 'queued' ORDER BY id LIMIT 1",
              "SELECT id FROM executions WHERE status = 'interrupted' ORDER BY id LIMIT 1",
              "SELECT id FROM executions WHERE status = 'running' AND (lease_until IS NULL OR lease_until < ?1) "
              "ORDER BY id LIMIT 1"}) {
          auto q = db.query(sql);
          if (std::string_view(sql).find("?1") != std::string_view::npos) q.bind(1, now);
          if (q.step()) {
            if (!id || q.int64(0) < *id) id = q.int64(0);
          } else if (q.error()) {
            return from_query(q, "finding a claimable execution");
          }
        }
        if (!id) return std::optional<ExecutionRecord>();
        auto u = db.query(
            "UPDATE executions SET attempts = attempts + CASE WHEN status = 'queued' THEN 0 ELSE 1 END, "
            "status = 'running', worker = ?2, lease_until = ?3, started_at = ?4, finished_at = NULL, "
            "result = NULL, error = NULL WHERE id = ?1");
        u.bind(1, *id).bind(2, worker).bind(3, now + lease.count()).bind(4, now_rfc3339());
        if (!u.run()) return from_query(u, "claiming execution");
        auto rec = execution_row(db, *id);
        if (!rec) return rec.error();
        if (started) {
          auto ev = insert_event(db, *id, "started", started(*rec));
          if (!ev) return ev.error();
        }
        return std::optional<ExecutionRecord>(std::move(rec).value());
      },
      true);
}

Result<std::vector<HeldExecution>> SqliteStore::renew_leases(const std::string& worker,
                                                            std::chrono::milliseconds lease) {
  return write<Result<std::vector<HeldExecution>>>(
      [&](SqliteDb& db) -> Result<std::vector<HeldExecution>> {
        auto q = db.query(
            "UPDATE executions SET lease_until = ?2 WHERE worker = ?1 AND status = 'running' "
            "RETURNING id, cancel_requested");
        q.bind(1, worker).bind(2, epoch_ms() + lease.count());
        std::vector<HeldExecution> held;
        while (q.step()) held.push_back({q.int64(0), q.int64(1) != 0});
        if (q.error()) return from_query(q, "renewing leases");
        std::sort(held.begin(), held.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
        return held;
      },
      true);
}

Result<std::vector<std::int64_t>> SqliteStore::cancel_requests(const std::string& worker) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT id FROM executions WHERE worker = ?1 AND status = 'running' AND cancel_requested = 1 ORDER BY id");
  q.bind(1, worker);
  std::vector<std::int64_t> ids;
  while (q.step()) ids.push_back(q.int64(0));
  if (q.error()) return from_query(q, "reading cancel requests");
  return ids;
}

Result<ExecutionRecord> SqliteStore::request_cancel(std::int64_t id) {
  return write<Result<ExecutionRecord>>(
      [&](SqliteDb& db) -> Result<ExecutionRecord> {
        auto e = execution_row(db, id);
        if (!e) return e.error();
        const auto status = job_status_name(e->status);
        if (final_status(status)) {
          return Error{ErrorCode::kConflict, "execution " + std::to_string(id) + " is " + std::string(status) +
                                                 ": only queued or running executions can be cancelled"};
        }
        auto q = db.query(
            e->status == JobStatus::kRunning
                ? "UPDATE executions SET cancel_requested = 1 WHERE id = ?1"
                : "UPDATE executions SET status = 'cancelled', finished_at = ?2, worker = NULL, lease_until = NULL "
                  "WHERE id = ?1");
        q.bind(1, id);
        if (e->status != JobStatus::kRunning) q.bind(2, now_rfc3339());
        if (!q.run()) return from_query(q, "cancelling execution");
        return execution_row(db, id);
      },
      true);
}

Result<std::int64_t> SqliteStore::count_waiting_executions() {
  VERBD_READER(r);
  auto q = r->query("SELECT count(*) FROM executions WHERE status IN ('queued', 'interrupted')");
  if (!q.step()) return from_query(q, "counting queued executions");
  return q.int64(0);
}

Result<std::int64_t> SqliteStore::append_execution_event(std::int64_t id, const std::string& event,
                                                         const std::string& data) {
  return write<Result<std::int64_t>>(
      [&](SqliteDb& db) -> Result<std::int64_t> { return insert_event(db, id, event, data); },
      true);
}

Result<std::vector<ExecutionEvent>> SqliteStore::execution_events(std::int64_t id, std::int64_t after,
                                                                 std::int32_t limit) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT id, event, data FROM execution_events WHERE execution_id = ?1 AND id > ?2 ORDER BY id LIMIT ?3");
  q.bind(1, id).bind(2, after).bind(3, std::int64_t{limit});
  std::vector<ExecutionEvent> events;
  while (q.step()) events.push_back({q.int64(0), q.text(1), q.text(2)});
  if (q.error()) return from_query(q, "reading execution events");
  return events;
}

Result<std::int64_t> SqliteStore::trim_execution_events(std::int64_t keep) {
  return write<Result<std::int64_t>>(
      [&](SqliteDb& db) -> Result<std::int64_t> {
        auto q = db.query(
            "DELETE FROM execution_events WHERE execution_id IN ("
            "SELECT id FROM executions WHERE status IN ('succeeded', 'failed', 'cancelled') "
            "ORDER BY finished_at DESC, id DESC LIMIT -1 OFFSET ?1)");
        q.bind(1, keep);
        if (!q.run()) return from_query(q, "trimming execution events");
        return static_cast<std::int64_t>(db.changes());
      },
      true);
}

}  // namespace verbd::storage
