// PgStore: execution jobs (the `executions` table), with SqliteStore's
// rules (storage/executions.cpp): claimed by workers of any process with
// SELECT … FOR UPDATE SKIP LOCKED and a lease by the database's clock,
// cancel requests on the row, and the jobs' events (execution_events,
// inserted with synchronous_commit off: a crash may lose the last progress
// events, never an outcome). Writes are job-only except
// finish_episode, which stores a robot trace as a demonstration; it locks
// the job's row, so that two attempts cannot both store one.
#include <algorithm>

#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

// The job's next event; its row must be locked by the caller's transaction
// (the ids are then taken one at a time).
Result<std::int64_t> insert_event(PgConn& c, std::int64_t id, const std::string& event, const std::string& data) {
  auto q = c.query(
      "INSERT INTO execution_events(execution_id, id, event, data) "
      "SELECT $1, coalesce(max(id), 0) + 1, $2, $3 FROM execution_events WHERE execution_id = $1 RETURNING id",
      PgParams().add(id).add(event).add(data));
  VERBD_PG_TRY(q);
  return q->int64(0, 0);
}

constexpr const char* kExecutionColumns =
    "e.id, v.name, e.scenario_id, e.scenario_index, e.request, e.status, e.attempts, e.result, e.error, "
    "e.model_version, e.created_at, e.started_at, e.finished_at, e.episode, e.demonstration_id, e.worker, "
    "e.cancel_requested";

// The database's clock in milliseconds since the epoch: every process's
// leases are measured by it.
constexpr const char* kNowMs = "(extract(epoch from clock_timestamp()) * 1000)::bigint";

ExecutionRecord execution_from_row(const PgRows& r, int i) {
  ExecutionRecord e;
  e.id = r.int64(i, 0);
  e.verb = r.text(i, 1);
  e.scenario_id = r.int64(i, 2);
  e.index = static_cast<std::int32_t>(r.int64(i, 3));
  e.request_json = r.text(i, 4);
  e.status = parse_job_status(r.text(i, 5)).value_or(JobStatus::kFailed);
  e.attempts = static_cast<std::int32_t>(r.int64(i, 6));
  e.result_json = r.opt_text(i, 7);
  e.error = r.opt_text(i, 8);
  if (!r.is_null(i, 9)) e.model_version = r.int64(i, 9);
  e.created_at = r.text(i, 10);
  e.started_at = r.opt_text(i, 11);
  e.finished_at = r.opt_text(i, 12);
  e.episode = r.boolean(i, 13);
  if (!r.is_null(i, 14)) e.demonstration_id = r.int64(i, 14);
  e.worker = r.opt_text(i, 15);
  e.cancel_requested = r.boolean(i, 16);
  return e;
}

}  // namespace

Result<ExecutionRecord> PgStore::execution_row(PgConn& c, std::int64_t id, bool lock) {
  auto q = c.query(std::string("SELECT ") + kExecutionColumns +
                       " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE e.id = $1" +
                       (lock ? " FOR UPDATE OF e" : ""),
                   PgParams().add(id));
  VERBD_PG_TRY(q);
  if (q->empty()) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
  return execution_from_row(*q, 0);
}

Result<ExecutionRecord> PgStore::create_execution(const NewExecution& job) {
  return write<Result<ExecutionRecord>>(
      [&](PgConn& c, WriteEffects&) -> Result<ExecutionRecord> {
        auto v = verb_row(c, job.verb, false);
        if (!v) return v.error();
        auto s = c.query("SELECT count FROM scenarios WHERE id = $1", PgParams().add(job.scenario_id));
        VERBD_PG_TRY(s);
        if (s->empty()) {
          return Error{ErrorCode::kNotFound, "no scenario set " + std::to_string(job.scenario_id), "scenario"};
        }
        const auto count = s->int64(0, 0);
        if (job.index < 0 || job.index >= count) {
          return Error{ErrorCode::kInvalid,
                       "index " + std::to_string(job.index) + " is out of range: scenario set " +
                           std::to_string(job.scenario_id) + " has " + std::to_string(count) + " scenarios",
                       "index"};
        }
        auto q = c.query(
            "INSERT INTO executions(verb_id, scenario_id, scenario_index, request, status, created_at, episode) "
            "VALUES ($1, $2, $3, $4, 'queued', $5, $6) RETURNING id",
            PgParams().add(v->id).add(job.scenario_id).add(std::int64_t{job.index}).add(job.request_json)
                .add(now_rfc3339()).add(job.episode));
        if (!q) {
          if (c.sqlstate() == kPgForeignKeyViolation) {
            return Error{ErrorCode::kNotFound, "no verb named '" + job.verb + "'", "verb"};
          }
          return q.error();
        }
        const auto id = q->int64(0, 0);
        if (job.idempotency) {
          auto cl = claim_idempotency(c, *job.idempotency, job.episode ? "episode" : "execution", {id});
          if (!cl) return cl.error();
        }
        return execution_row(c, id);
      },
      true);
}

Result<ExecutionRecord> PgStore::get_execution(std::int64_t id) {
  return read<Result<ExecutionRecord>>([&](PgConn& c) { return execution_row(c, id); });
}

Result<Paged<ExecutionRecord>> PgStore::list_executions(const ExecutionFilter& f) {
  return read<Result<Paged<ExecutionRecord>>>([&](PgConn& c) -> Result<Paged<ExecutionRecord>> {
    PgParams p;
    p.add(f.page.after_id).add(std::int64_t{f.page.size} + 1);
    std::string where = "e.id > $1";
    if (f.verb) {
      auto v = verb_row(c, *f.verb, false);
      if (!v) return v.error();
      p.add(v->id);
      where += " AND e.verb_id = $" + std::to_string(p.size());
    }
    if (f.status) {
      p.add(job_status_name(*f.status));
      where += " AND e.status = $" + std::to_string(p.size());
    }
    if (f.episode) {
      p.add(*f.episode);
      where += " AND e.episode = $" + std::to_string(p.size());
    }
    auto q = c.query(std::string("SELECT ") + kExecutionColumns + " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE " +
                         where + " ORDER BY e.id LIMIT $2",
                     p);
    VERBD_PG_TRY(q);
    std::vector<ExecutionRecord> rows;
    for (int i = 0; i < q->size(); ++i) rows.push_back(execution_from_row(*q, i));
    return page_of(std::move(rows), f.page);
  });
}

Result<ExecutionRecord> PgStore::update_execution(std::int64_t id, const ExecutionUpdate& u) {
  return write_execution(id, u, nullptr);
}

Result<ExecutionRecord> PgStore::finish_episode(std::int64_t id, const ExecutionUpdate& u,
                                                const NewDemonstration& robot_trace) {
  return write_execution(id, u, &robot_trace);
}

Result<ExecutionRecord> PgStore::write_execution(std::int64_t id, const ExecutionUpdate& u,
                                                 const NewDemonstration* robot_trace) {
  return write<Result<ExecutionRecord>>(
      [&](PgConn& c, WriteEffects&) -> Result<ExecutionRecord> {
        const auto now = now_rfc3339();
        if (u.worker) {
          // The row locked: a claim by another worker waits for this check's transaction.
          auto e = execution_row(c, id, true);
          if (!e) return e.error();
          if (e->status != JobStatus::kRunning || e->worker != u.worker) {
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
          auto e = execution_row(c, id, true);
          if (!e) return e.error();
          if (!e->episode) {
            return Error{ErrorCode::kInvalid, "execution " + std::to_string(id) + " is not a teaching episode", "id"};
          }
          if (!e->demonstration_id) {  // a re-run after a crash keeps the first one
            auto v = verb_row(c, e->verb, false);
            if (!v) return v.error();
            auto demo_id = insert_demos(c, *v, {robot_trace}, 0);  // unlabelled: no change to count
            if (!demo_id) return demo_id.error();
            auto link = c.query("UPDATE executions SET demonstration_id = $2 WHERE id = $1",
                                PgParams().add(id).add(demo_id->front()));
            VERBD_PG_TRY(link);
          }
        }
        Result<PgRows> q = Error{};
        if (u.status == JobStatus::kRunning) {
          q = c.query(
              "UPDATE executions SET status = 'running', started_at = $2, finished_at = NULL, result = NULL, "
              "error = NULL WHERE id = $1",
              PgParams().add(id).add(now));
        } else {
          q = c.query(
              "UPDATE executions SET status = $2, result = $3, error = $4, "
              "model_version = coalesce($5::bigint, model_version), worker = NULL, lease_until = NULL, "
              // a worker handing a job back: another attempt follows
              "attempts = attempts + CASE WHEN $2 = 'queued' AND $7::text IS NOT NULL THEN 1 ELSE 0 END, "
              "started_at = CASE WHEN $2 = 'queued' AND $7::text IS NOT NULL THEN NULL ELSE started_at END, "
              "finished_at = CASE WHEN $2 = 'queued' THEN NULL ELSE $6 END WHERE id = $1",
              PgParams().add(id).add(job_status_name(u.status)).add_opt(u.result_json).add_opt(u.error)
                  .add_opt(u.model_version).add(now).add_opt(u.worker));
        }
        VERBD_PG_TRY(q);
        if (q->affected() == 0) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
        auto rec = execution_row(c, id);
        if (rec && u.event) {
          // The row is locked by the UPDATE: the event ids are taken one at a time.
          auto ev = insert_event(c, id, std::string(job_status_name(rec->status)), u.event(*rec));
          if (!ev) return ev.error();
        }
        return rec;
      },
      robot_trace == nullptr);  // a stored robot trace is a demonstration: readers must see it
}

Result<std::vector<std::int64_t>> PgStore::requeue_executions() {
  return write<Result<std::vector<std::int64_t>>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::vector<std::int64_t>> {
        auto u = c.query(
            "UPDATE executions SET status = 'queued', attempts = attempts + 1, started_at = NULL, "
            "finished_at = NULL, result = NULL, error = NULL, worker = NULL, lease_until = NULL "
            "WHERE status IN ('running', 'interrupted')");
        VERBD_PG_TRY(u);
        auto q = c.query("SELECT id FROM executions WHERE status = 'queued' ORDER BY id");
        VERBD_PG_TRY(q);
        std::vector<std::int64_t> ids;
        for (int i = 0; i < q->size(); ++i) ids.push_back(q->int64(i, 0));
        return ids;
      },
      true);
}

// ---------------------------------------------------------------- workers

Result<std::optional<ExecutionRecord>> PgStore::claim_execution(const std::string& worker,
                                                                std::chrono::milliseconds lease,
                                                                const StartedEvent& started) {
  return write<Result<std::optional<ExecutionRecord>>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::optional<ExecutionRecord>> {
        // The oldest claimable job that no other claimer holds locked.
        auto pick = c.query(std::string("SELECT id FROM executions WHERE status IN ('queued', 'interrupted') "
                                        "OR (status = 'running' AND (lease_until IS NULL OR lease_until < ") +
                                kNowMs + ")) ORDER BY id LIMIT 1 FOR UPDATE SKIP LOCKED");
        VERBD_PG_TRY(pick);
        if (pick->empty()) return std::optional<ExecutionRecord>();
        const std::int64_t id = pick->int64(0, 0);
        auto u = c.query(std::string("UPDATE executions SET attempts = attempts + CASE WHEN status = 'queued' "
                                     "THEN 0 ELSE 1 END, status = 'running', worker = $2, lease_until = ") +
                             kNowMs + " + $3, started_at = $4, finished_at = NULL, result = NULL, error = NULL "
                                      "WHERE id = $1",
                         PgParams().add(id).add(worker).add(static_cast<std::int64_t>(lease.count())).add(now_rfc3339()));
        VERBD_PG_TRY(u);
        auto rec = execution_row(c, id);
        if (!rec) return rec.error();
        if (started) {
          auto ev = insert_event(c, id, "started", started(*rec));
          if (!ev) return ev.error();
        }
        return std::optional<ExecutionRecord>(std::move(rec).value());
      },
      true);
}

Result<std::vector<HeldExecution>> PgStore::renew_leases(const std::string& worker, std::chrono::milliseconds lease) {
  return write<Result<std::vector<HeldExecution>>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::vector<HeldExecution>> {
        auto q = c.query(std::string("UPDATE executions SET lease_until = ") + kNowMs +
                             " + $2 WHERE worker = $1 AND status = 'running' RETURNING id, cancel_requested",
                         PgParams().add(worker).add(static_cast<std::int64_t>(lease.count())));
        VERBD_PG_TRY(q);
        std::vector<HeldExecution> held;
        for (int i = 0; i < q->size(); ++i) held.push_back({q->int64(i, 0), q->boolean(i, 1)});
        std::sort(held.begin(), held.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
        return held;
      },
      true);
}

Result<std::vector<std::int64_t>> PgStore::cancel_requests(const std::string& worker) {
  return read<Result<std::vector<std::int64_t>>>([&](PgConn& c) -> Result<std::vector<std::int64_t>> {
    auto q = c.query(
        "SELECT id FROM executions WHERE worker = $1 AND status = 'running' AND cancel_requested ORDER BY id",
        PgParams().add(worker));
    VERBD_PG_TRY(q);
    std::vector<std::int64_t> ids;
    for (int i = 0; i < q->size(); ++i) ids.push_back(q->int64(i, 0));
    return ids;
  });
}

Result<ExecutionRecord> PgStore::request_cancel(std::int64_t id) {
  return write<Result<ExecutionRecord>>(
      [&](PgConn& c, WriteEffects&) -> Result<ExecutionRecord> {
        auto e = execution_row(c, id, true);
        if (!e) return e.error();
        if (e->status == JobStatus::kSucceeded || e->status == JobStatus::kFailed ||
            e->status == JobStatus::kCancelled) {
          return Error{ErrorCode::kConflict, "execution " + std::to_string(id) + " is " +
                                                 std::string(job_status_name(e->status)) +
                                                 ": only queued or running executions can be cancelled"};
        }
        auto q = e->status == JobStatus::kRunning
                     ? c.query("UPDATE executions SET cancel_requested = true WHERE id = $1", PgParams().add(id))
                     : c.query("UPDATE executions SET status = 'cancelled', finished_at = $2, worker = NULL, "
                               "lease_until = NULL WHERE id = $1",
                               PgParams().add(id).add(now_rfc3339()));
        VERBD_PG_TRY(q);
        return execution_row(c, id);
      },
      true);
}

Result<std::int64_t> PgStore::count_waiting_executions() {
  return read<Result<std::int64_t>>([&](PgConn& c) -> Result<std::int64_t> {
    auto q = c.query("SELECT count(*) FROM executions WHERE status IN ('queued', 'interrupted')");
    VERBD_PG_TRY(q);
    return q->int64(0, 0);
  });
}

Result<std::int64_t> PgStore::append_execution_event(std::int64_t id, const std::string& event,
                                                     const std::string& data) {
  return write<Result<std::int64_t>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::int64_t> {
        // Progress after every action: not worth a WAL flush each.
        auto off = c.exec("SET LOCAL synchronous_commit = off");
        if (!off) return off.error();
        // The job's row locked: its events get their ids one at a time.
        auto row = c.query("SELECT id FROM executions WHERE id = $1 FOR UPDATE", PgParams().add(id));
        VERBD_PG_TRY(row);
        if (row->empty()) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
        return insert_event(c, id, event, data);
      },
      true);
}

Result<std::vector<ExecutionEvent>> PgStore::execution_events(std::int64_t id, std::int64_t after,
                                                             std::int32_t limit) {
  return read<Result<std::vector<ExecutionEvent>>>([&](PgConn& c) -> Result<std::vector<ExecutionEvent>> {
    auto q = c.query(
        "SELECT id, event, data FROM execution_events WHERE execution_id = $1 AND id > $2 ORDER BY id LIMIT $3",
        PgParams().add(id).add(after).add(std::int64_t{limit}));
    VERBD_PG_TRY(q);
    std::vector<ExecutionEvent> events;
    for (int i = 0; i < q->size(); ++i) events.push_back({q->int64(i, 0), q->text(i, 1), q->text(i, 2)});
    return events;
  });
}

Result<std::int64_t> PgStore::trim_execution_events(std::int64_t keep) {
  return write<Result<std::int64_t>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::int64_t> {
        // The newest finished job past the kept ones (an index walk of
        // `keep` rows); the events of it and of every older finished job go.
        // Only jobs with events are joined: the cost follows the event
        // table, not every job ever run.
        auto q = c.query(
            "WITH cutoff AS (SELECT finished_at, id FROM executions "
            "WHERE status IN ('succeeded', 'failed', 'cancelled') ORDER BY finished_at DESC, id DESC "
            "OFFSET $1 LIMIT 1) "
            "DELETE FROM execution_events ev USING executions e, cutoff "
            "WHERE e.id = ev.execution_id AND e.status IN ('succeeded', 'failed', 'cancelled') "
            "AND (e.finished_at, e.id) <= (cutoff.finished_at, cutoff.id)",
            PgParams().add(keep));
        VERBD_PG_TRY(q);
        return q->affected();
      },
      true);
}

}  // namespace verbd::storage
