// PgStore: training claims (the `training_claims` table), which let one
// process at a time build a verb's models (Store::claim_training). The
// lease is kept on the database's clock.
#include "storage/pg_store_internal.h"

namespace verbd::storage {

Result<TrainingClaim> PgStore::claim_training(std::int64_t verb_id, const std::string& owner,
                                              std::chrono::milliseconds lease) {
  return write<Result<TrainingClaim>>(
      [&](PgConn& c, WriteEffects&) -> Result<TrainingClaim> {
        // Taken when free, ours, or expired. Two claims at once: the second
        // waits for the first's row, then finds it live and another's (its
        // WHERE is false: no row is returned). An unknown verb fails the
        // foreign key.
        auto q = c.query(
            "INSERT INTO training_claims(verb_id, owner, lease_until) "
            "VALUES ($1, $2, clock_timestamp() + $3 * interval '1 millisecond') "
            "ON CONFLICT (verb_id) DO UPDATE SET owner = excluded.owner, lease_until = excluded.lease_until "
            "WHERE training_claims.owner = excluded.owner OR training_claims.lease_until <= clock_timestamp() "
            "RETURNING 1",
            PgParams().add(verb_id).add(owner).add(static_cast<std::int64_t>(lease.count())));
        if (!q && c.sqlstate() == kPgForeignKeyViolation) {
          return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
        }
        VERBD_PG_TRY(q);
        // The counters after the claim (READ COMMITTED: a snapshot of this
        // statement), so that they include the models of every build whose
        // claim was released before this one was granted.
        auto v = c.query("SELECT changes, trained_through FROM verbs WHERE id = $1", PgParams().add(verb_id));
        VERBD_PG_TRY(v);
        if (v->empty()) return Error{ErrorCode::kNotFound, "no verb " + std::to_string(verb_id), "verb"};
        TrainingClaim claim{!q->empty(), v->int64(0, 0), v->int64(0, 1)};
        return claim;
      },
      true);
}

Status PgStore::release_training(std::int64_t verb_id, const std::string& owner) {
  return write<Status>(
      [&](PgConn& c, WriteEffects&) -> Status {
        auto q = c.query("DELETE FROM training_claims WHERE verb_id = $1 AND owner = $2",
                         PgParams().add(verb_id).add(owner));
        VERBD_PG_TRY(q);
        return Status::Ok();
      },
      true);
}

}  // namespace verbd::storage
