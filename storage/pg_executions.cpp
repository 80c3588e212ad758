// PgStore: execution jobs (the `executions` table), with SqliteStore's
// rules (storage/executions.cpp). Writes are job-only except
// finish_episode, which stores a robot trace as a demonstration; it locks
// the job's row, so that two attempts cannot both store one.
#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

constexpr const char* kExecutionColumns =
    "e.id, v.name, e.scenario_id, e.scenario_index, e.request, e.status, e.attempts, e.result, e.error, "
    "e.model_version, e.created_at, e.started_at, e.finished_at, e.episode, e.demonstration_id";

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
            auto demo_id = insert_demo(c, *v, *robot_trace, 0);  // unlabelled: no change to count
            if (!demo_id) return demo_id.error();
            auto link = c.query("UPDATE executions SET demonstration_id = $2 WHERE id = $1",
                                PgParams().add(id).add(*demo_id));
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
              "model_version = coalesce($5::bigint, model_version), "
              "finished_at = CASE WHEN $2 = 'queued' THEN NULL ELSE $6 END WHERE id = $1",
              PgParams().add(id).add(job_status_name(u.status)).add_opt(u.result_json).add_opt(u.error)
                  .add_opt(u.model_version).add(now));
        }
        VERBD_PG_TRY(q);
        if (q->affected() == 0) return Error{ErrorCode::kNotFound, "no execution " + std::to_string(id), "id"};
        return execution_row(c, id);
      },
      robot_trace == nullptr);  // a stored robot trace is a demonstration: readers must see it
}

Result<std::vector<std::int64_t>> PgStore::requeue_executions() {
  return write<Result<std::vector<std::int64_t>>>(
      [&](PgConn& c, WriteEffects&) -> Result<std::vector<std::int64_t>> {
        auto u = c.query(
            "UPDATE executions SET status = 'queued', attempts = attempts + 1, started_at = NULL, "
            "finished_at = NULL, result = NULL, error = NULL WHERE status IN ('running', 'interrupted')");
        VERBD_PG_TRY(u);
        auto q = c.query("SELECT id FROM executions WHERE status = 'queued' ORDER BY id");
        VERBD_PG_TRY(q);
        std::vector<std::int64_t> ids;
        for (int i = 0; i < q->size(); ++i) ids.push_back(q->int64(i, 0));
        return ids;
      },
      true);
}

}  // namespace verbd::storage
