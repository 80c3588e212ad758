// PgStore: API keys (hashed; the secret is never stored) and the
// idempotency records of create requests.
#include "storage/pg_store_internal.h"

namespace verbd::storage {

namespace {

// Expired records one claim purges (as SqliteStore's, storage/keys.cpp).
constexpr std::int64_t kPurgePerClaim = 64;
// The advisory lock replace_api_keys takes: two processes starting together
// with the same key file replace the set one after the other.
constexpr std::int64_t kApiKeysLock = 0x7665726264'02;

}  // namespace

std::string PgStore::idempotency_cutoff() const {
  return rfc3339(std::chrono::system_clock::now() - options_.idempotency_ttl);
}

Result<std::int64_t> PgStore::purge_idempotency(PgConn& c, std::int64_t batch) {
  // SKIP LOCKED: two processes purging at once take different records.
  auto q = c.query(
      "DELETE FROM idempotency_keys WHERE key IN (SELECT key FROM idempotency_keys WHERE created_at < $1 "
      "ORDER BY created_at LIMIT $2 FOR UPDATE SKIP LOCKED)",
      PgParams().add(idempotency_cutoff()).add(batch));
  VERBD_PG_TRY(q);
  return q->affected();
}

Status PgStore::claim_idempotency(PgConn& c, const IdempotencyKey& idem, const std::string& kind,
                                  const std::vector<std::int64_t>& ids) {
  if (auto p = purge_idempotency(c, kPurgePerClaim); !p) return p.error();
  // The key's primary key decides between two processes claiming it at
  // once: the second waits for the first's commit and then updates nothing
  // (a live record) — a replay. A record that expired is replaced.
  auto q = c.query(
      "INSERT INTO idempotency_keys(key, fingerprint, kind, ids, created_at) VALUES ($1, $2, $3, $4, $5) "
      "ON CONFLICT (key) DO UPDATE SET fingerprint = excluded.fingerprint, kind = excluded.kind, "
      "ids = excluded.ids, created_at = excluded.created_at WHERE idempotency_keys.created_at < $6 RETURNING key",
      PgParams().add(idem.key).add(idem.fingerprint).add(kind).add(ids_json(ids)).add(now_rfc3339())
          .add(idempotency_cutoff()));
  VERBD_PG_TRY(q);
  if (q->empty()) return Error{ErrorCode::kReplay, "idempotency key already used", "Idempotency-Key"};
  return Status::Ok();
}

Result<std::optional<IdempotencyRecord>> PgStore::find_idempotency(const std::string& key) {
  return read<Result<std::optional<IdempotencyRecord>>>(
      [&](PgConn& c) -> Result<std::optional<IdempotencyRecord>> {
        auto q = c.query("SELECT fingerprint, kind, ids FROM idempotency_keys WHERE key = $1 AND created_at >= $2",
                         PgParams().add(key).add(idempotency_cutoff()));
        VERBD_PG_TRY(q);
        if (q->empty()) return std::optional<IdempotencyRecord>{};
        return std::optional<IdempotencyRecord>(IdempotencyRecord{q->text(0, 0), q->text(0, 1), parse_ids(q->text(0, 2))});
      });
}

Status PgStore::replace_api_keys(const std::vector<ApiKey>& keys) {
  return write<Status>(
      [&](PgConn& c, WriteEffects&) -> Status {
        auto l = c.query("SELECT pg_advisory_xact_lock($1)", PgParams().add(kApiKeysLock));
        VERBD_PG_TRY(l);
        auto d = c.query("DELETE FROM api_keys");
        VERBD_PG_TRY(d);
        const auto now = now_rfc3339();
        for (const auto& k : keys) {
          auto q = c.query("INSERT INTO api_keys(name, sha256, scope, created_at) VALUES ($1, $2, $3, $4)",
                           PgParams().add(k.name).add(k.sha256_hex).add(k.can_write ? "write" : "read").add(now));
          if (!q) {
            if (c.sqlstate() != kPgUniqueViolation) return q.error();
            return Error{ErrorCode::kInvalid, "api key '" + k.name + "': a duplicate name or hash", "api_keys"};
          }
        }
        return Status::Ok();
      },
      true);
}

}  // namespace verbd::storage
