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
    : options_(std::move(options)),
      writer_db_(std::move(writer)),
      exclusions_(options_.training_check, options_.on_excluded),
      writer_([this] { return end_batch(); }, options_.max_batch) {}

Status SqliteStore::end_batch() {
  if (!txn_open_) return Status::Ok();  // no write began one, or SQLite rolled it back
  txn_open_ = false;
  std::string error;
  if (writer_db_->exec("COMMIT", &error)) return Status::Ok();
  // Read before ROLLBACK replaces it.
  const int rc = writer_db_->error_code();
  Error failed = from_sqlite(rc, "committing a write", error);
  // SQLite rolls a transaction back by itself after some I/O errors; then
  // this ROLLBACK fails harmlessly.
  writer_db_->exec("ROLLBACK", nullptr);
  txns_.back() = {failed, rc};
  return failed;
}

SqliteStore::~SqliteStore() = default;  // writer_ goes first: the queued writes finish

void SqliteStore::set_training_listener(TrainingListener listener) {
  // On the writer thread, between batches: the listener is only ever called
  // there, so once this returns the previous one runs no more and its owner
  // may go.
  (void)writer_.run_alone([&] { listener_ = std::move(listener); });
}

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
  // Keys that expired while the server was down go now, in bounded
  // transactions so that a large backlog never holds the file lock long.
  constexpr std::int64_t kPurgeBatch = 1000;
  for (;;) {
    auto purged = store->write<Result<std::int64_t>>(
        [&](SqliteDb& w) { return store->purge_idempotency(w, kPurgeBatch); }, true);
    if (!purged) return purged.error();
    if (*purged < kPurgeBatch) break;
  }
  return store;
}

}  // namespace verbd::storage
