// open_store: the Store a `--db` value names. A libpq connection URI
// (postgresql://… or postgres://…) opens the PostgreSQL store
// (storage/pg_store.h); anything else is the path of a SQLite file
// (storage/sqlite_store.h), created when missing.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>

#include "core/qual/result.h"
#include "storage/store.h"
#include "storage/training_exclusions.h"

namespace verbd::storage {

// What both backends take, and what only one of them uses.
struct StoreOptions {
  // An idempotency record older than this is forgotten (SqliteOptions).
  std::chrono::milliseconds idempotency_ttl = std::chrono::hours(24);
  // Today's work limits for stored demonstrations, and who hears of each
  // one they leave out of training (SqliteOptions::training_check).
  TrainingExclusions::Check training_check{};
  TrainingExclusions::OnExcluded on_excluded{};
  // How long a call waits for the database: SQLite's busy timeout, or a
  // free connection of the PostgreSQL pool.
  int busy_timeout_ms = 5000;

  // SQLite only: the VFS (SqliteOptions::vfs) and group commit's batch.
  std::string vfs{};
  std::size_t max_batch = 256;

  // PostgreSQL only: the connection pool (PgOptions::pool_size) and the
  // watcher's poll interval (PgOptions::poll_interval).
  int pool_size = 16;
  std::chrono::milliseconds poll_interval = std::chrono::milliseconds(250);
};

// Whether `db` names a PostgreSQL database (starts postgresql:// or postgres://).
bool is_postgres_url(const std::string& db);

// `db` fit for a log: a PostgreSQL URI's password (user:SECRET@ or
// password=SECRET) replaced by ***; a file path as it is.
std::string redacted_db(const std::string& db);

// Opens (and migrates) the store `db` names; the errors of SqliteStore::open
// or PgStore::open.
Result<std::unique_ptr<Store>> open_store(const std::string& db, const StoreOptions& options);

}  // namespace verbd::storage
