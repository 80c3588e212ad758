// SqliteStore: training claims (the `training_claims` table), which let one
// process at a time build a verb's models when several share the file.
#include "storage/sqlite_store_internal.h"

namespace verbd::storage {

namespace {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Result<TrainingClaim> SqliteStore::claim_training(std::int64_t verb_id, const std::string& owner,
                                                  std::chrono::milliseconds lease) {
  return write<Result<TrainingClaim>>(
      [&](SqliteDb& db) -> Result<TrainingClaim> {
        TrainingClaim claim;
        {
          auto q = db.query("SELECT changes, trained_through FROM verbs WHERE id = ?1");
          q.bind(1, verb_id);
          if (!q.step()) {
            if (q.error()) return from_query(q, "reading verb");
            return Error{ErrorCode::kNotFound, "no verb with id " + std::to_string(verb_id), "verb"};
          }
          claim.changes = q.int64(0);
          claim.trained_through = q.int64(1);
        }
        // Taken when free, ours, or expired; a live claim of another owner
        // stays (the upsert's WHERE is false: no row changes).
        const std::int64_t now = now_ms();
        auto q = db.query(
            "INSERT INTO training_claims(verb_id, owner, lease_until) VALUES (?1, ?2, ?3) "
            "ON CONFLICT(verb_id) DO UPDATE SET owner = excluded.owner, lease_until = excluded.lease_until "
            "WHERE training_claims.owner = excluded.owner OR training_claims.lease_until <= ?4");
        q.bind(1, verb_id).bind(2, owner).bind(3, now + lease.count()).bind(4, now);
        if (!q.run()) return from_query(q, "claiming training");
        claim.granted = db.changes() > 0;
        return claim;
      },
      true);
}

Status SqliteStore::release_training(std::int64_t verb_id, const std::string& owner) {
  return write<Status>(
      [&](SqliteDb& db) -> Status {
        auto q = db.query("DELETE FROM training_claims WHERE verb_id = ?1 AND owner = ?2");
        q.bind(1, verb_id).bind(2, owner);
        if (!q.run()) return from_query(q, "releasing training");
        return Status::Ok();
      },
      true);
}

}  // namespace verbd::storage
