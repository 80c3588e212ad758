// SqliteStore: operations — counts for /metrics, the /readyz ping and
// write fault, and the WAL checkpoint at shutdown.
#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

Result<StoreStats> SqliteStore::stats() {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT (SELECT count(*) FROM verbs), (SELECT count(*) FROM demonstrations), (SELECT count(*) FROM models)");
  if (!q.step()) return from_query(q, "reading counts");
  StoreStats s;
  s.verbs = q.int64(0);
  s.demonstrations = q.int64(1);
  s.models = q.int64(2);
  auto sc = r->query("SELECT count(*) FROM scenarios");
  if (!sc.step()) return from_query(sc, "reading counts");
  s.scenario_sets = sc.int64(0);
  for (auto st : kJobStatuses) s.executions.emplace_back(st, 0);
  auto ex = r->query("SELECT status, count(*) FROM executions GROUP BY status");
  while (ex.step()) {
    if (auto st = parse_job_status(ex.text(0))) {
      for (auto& [k, n] : s.executions)
        if (k == *st) n = ex.int64(1);
    }
  }
  if (ex.error()) return from_query(ex, "counting executions");
  auto v = r->query("PRAGMA user_version");
  if (v.step()) s.schema_version = static_cast<int>(v.int64(0));
  return s;
}

Status SqliteStore::ping() {
  VERBD_READER(r);
  auto q = r->query("PRAGMA user_version");
  if (!q.step()) return from_query(q, "ping");
  if (q.int64(0) != kSchemaVersion) {
    return Error{ErrorCode::kUnavailable,
                 "schema version " + std::to_string(q.int64(0)) + " is not " + std::to_string(kSchemaVersion), "db"};
  }
  return Status::Ok();
}

void SqliteStore::note_write(int rc, const Error* error) {
  const int primary = rc & 0xff;
  std::lock_guard lock(fault_mu_);
  if (error == nullptr) {
    write_fault_.reset();
  } else if (primary == SQLITE_FULL || primary == SQLITE_IOERR) {
    write_fault_ = *error;
  }
}

std::optional<Error> SqliteStore::write_fault() const {
  std::lock_guard lock(fault_mu_);
  return write_fault_;
}

Status SqliteStore::checkpoint() {
  std::optional<Status> out;
  auto ran = writer_.run_alone([&] {
    auto q = writer_db_->query("PRAGMA wal_checkpoint(TRUNCATE)");
    if (!q.step()) out.emplace(from_query(q, "checkpoint"));
    else if (q.int64(0) != 0) out.emplace(Error{ErrorCode::kUnavailable, "checkpoint blocked by a reader", ""});
    else out.emplace(Status::Ok());
  });
  if (!out) return ran;
  return std::move(*out);
}

}  // namespace verbd::storage
