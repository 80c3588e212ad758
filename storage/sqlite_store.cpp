#include "storage/sqlite_store.h"

#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

SqliteStore::Reader SqliteStore::reader() {
  {
    std::lock_guard lock(pool_mu_);
    if (!idle_readers_.empty()) {
      auto db = std::move(idle_readers_.back());
      idle_readers_.pop_back();
      return Reader(this, std::move(db));
    }
  }
  std::string error;
  auto db = SqliteDb::open(options_.path, false, options_.busy_timeout_ms, options_.vfs, &error);
  if (db) db->exec("PRAGMA query_only=ON;", nullptr);
  return Reader(this, std::move(db));
}

SqliteStore::SqliteStore(SqliteOptions options, std::unique_ptr<SqliteDb> writer)
    : options_(std::move(options)), writer_db_(std::move(writer)) {}

SqliteStore::~SqliteStore() = default;  // writer_ goes first: the queued writes finish

Result<std::unique_ptr<SqliteStore>> SqliteStore::open(const SqliteOptions& options) {
  std::string error;
  auto db = SqliteDb::open(options.path, true, options.busy_timeout_ms, options.vfs, &error);
  if (!db) return Error{ErrorCode::kUnavailable, error, "db"};
  {
    auto q = db->query("PRAGMA journal_mode=WAL");
    if (!q.step() || q.text(0) != "wal") {
      return Error{ErrorCode::kInvalid,
                   options.path + " is not a database verbd can use (journal_mode=WAL failed: " +
                       q.error().value_or(q.text(0)) + ")",
                   "db"};
    }
  }
  if (auto m = migrate(*db, options.path); !m) return m.error();
  auto store = std::unique_ptr<SqliteStore>(new SqliteStore(options, std::move(db)));
  // Files written before Verb FSMs were stored: train them once, now.
  auto backfill = store->write<Status>([&](SqliteDb& w) { return store->backfill_vfsms(w); });
  if (!backfill) return backfill.error();
  return store;
}

}  // namespace verbd::storage
