// SqliteStore: API keys (hashed; the secret is never stored) and the
// idempotency records of create requests.
#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

// Expired records one claim purges: a claim's own cost stays bounded however
// many keys expired at once; a busy server purges as fast as keys arrive.
constexpr std::int64_t kPurgePerClaim = 64;

}  // namespace

std::string SqliteStore::idempotency_cutoff() const {
  return rfc3339(std::chrono::system_clock::now() - options_.idempotency_ttl);
}

Result<std::int64_t> SqliteStore::purge_idempotency(SqliteDb& db, std::int64_t batch) {
  auto q = db.query(
      "DELETE FROM idempotency_keys WHERE key IN "
      "(SELECT key FROM idempotency_keys WHERE created_at < ?1 ORDER BY created_at LIMIT ?2)");
  q.bind(1, idempotency_cutoff()).bind(2, batch);
  if (!q.run()) return from_query(q, "purging expired idempotency keys");
  return static_cast<std::int64_t>(db.changes());
}

Status SqliteStore::claim_idempotency(SqliteDb& db, const IdempotencyKey& idem, const std::string& kind,
                                     const std::vector<std::int64_t>& ids) {
  if (auto p = purge_idempotency(db, kPurgePerClaim); !p) return p.error();
  // A key whose record expired is a new request: the record is replaced.
  auto q = db.query(
      "INSERT INTO idempotency_keys(key, fingerprint, kind, ids, created_at) VALUES (?1, ?2, ?3, ?4, ?5) "
      "ON CONFLICT(key) DO UPDATE SET fingerprint = excluded.fingerprint, kind = excluded.kind, "
      "ids = excluded.ids, created_at = excluded.created_at WHERE idempotency_keys.created_at < ?6");
  q.bind(1, idem.key).bind(2, idem.fingerprint).bind(3, kind).bind(4, ids_json(ids)).bind(5, now_rfc3339())
      .bind(6, idempotency_cutoff());
  if (!q.run()) return from_query(q, "recording idempotency key");
  if (db.changes() == 0) return Error{ErrorCode::kReplay, "idempotency key already used", "Idempotency-Key"};
  return Status::Ok();
}

Result<std::optional<IdempotencyRecord>> SqliteStore::find_idempotency(const std::string& key) {
  VERBD_READER(r);
  auto q = r->query("SELECT fingerprint, kind, ids FROM idempotency_keys WHERE key = ?1 AND created_at >= ?2");
  q.bind(1, key).bind(2, idempotency_cutoff());
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading idempotency key");
    return std::optional<IdempotencyRecord>{};
  }
  IdempotencyRecord rec{q.text(0), q.text(1), parse_ids(q.text(2))};
  return std::optional<IdempotencyRecord>(std::move(rec));
}

Status SqliteStore::replace_api_keys(const std::vector<ApiKey>& keys) {
  return write<Status>([&](SqliteDb& db) -> Status {
    auto d = db.query("DELETE FROM api_keys");
    if (!d.run()) return from_query(d, "replacing api keys");
    const auto now = now_rfc3339();
    for (const auto& k : keys) {
      auto q = db.query("INSERT INTO api_keys(name, sha256, scope, created_at) VALUES (?1, ?2, ?3, ?4)");
      q.bind(1, k.name).bind(2, k.sha256_hex).bind(3, k.can_write ? "write" : "read").bind(4, now);
      if (!q.run()) {
        return Error{ErrorCode::kInvalid, "api key '" + k.name + "': " + q.error().value_or(""), "api_keys"};
      }
    }
    return Status::Ok();
  });
}

}  // namespace verbd::storage
