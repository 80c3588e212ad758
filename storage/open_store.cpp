#include "storage/open_store.h"

#include "storage/pg_store.h"
#include "storage/sqlite_store.h"

namespace verbd::storage {

bool is_postgres_url(const std::string& db) {
  return db.rfind("postgresql://", 0) == 0 || db.rfind("postgres://", 0) == 0;
}

std::string redacted_db(const std::string& db) {
  if (!is_postgres_url(db)) return db;
  std::string out = db;
  const auto scheme = out.find("://") + 3;
  const auto at = out.find('@', scheme);
  const auto colon = out.find(':', scheme);
  if (at != std::string::npos && colon != std::string::npos && colon < at) {
    out.replace(colon + 1, at - colon - 1, "***");
  }
  for (auto p = out.find("password="); p != std::string::npos; p = out.find("password=", p + 1)) {
    const auto start = p + 9;
    const auto end = out.find('&', start);
    out.replace(start, (end == std::string::npos ? out.size() : end) - start, "***");
  }
  return out;
}

Result<std::unique_ptr<Store>> open_store(const std::string& db, const StoreOptions& options) {
  if (is_postgres_url(db)) {
    PgOptions pg;
    pg.uri = db;
    pg.pool_size = options.pool_size;
    pg.pool_wait = std::chrono::milliseconds(options.busy_timeout_ms);
    pg.poll_interval = options.poll_interval;
    pg.idempotency_ttl = options.idempotency_ttl;
    pg.training_check = options.training_check;
    pg.on_excluded = options.on_excluded;
    auto s = PgStore::open(pg);
    if (!s) return s.error();
    return std::unique_ptr<Store>(std::move(s).value());
  }
  SqliteOptions lite{db, options.busy_timeout_ms};
  lite.vfs = options.vfs;
  lite.idempotency_ttl = options.idempotency_ttl;
  lite.training_check = options.training_check;
  lite.on_excluded = options.on_excluded;
  lite.max_batch = options.max_batch;
  auto s = SqliteStore::open(lite);
  if (!s) return s.error();
  return std::unique_ptr<Store>(std::move(s).value());
}

}  // namespace verbd::storage
