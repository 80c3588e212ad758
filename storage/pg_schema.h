// The schema of a verbd PostgreSQL database: its tables, versioned by the
// `schema_version` table (one row per applied version), and the migrations
// that bring an older database to the current version. The PostgreSQL
// store has its own version sequence, independent of the SQLite file's
// (storage/schema.h). Internal to PgStore (storage/pg_store.h).
//
// pg_migrate() runs every pending migration in one transaction, under
// pg_advisory_xact_lock(kPgMigrationLock): two processes starting together
// on a fresh database migrate it once (the second waits, then finds it
// current); a database is either at its old version or at the current one.
#pragma once

#include <cstdint>
#include <string>

#include "core/qual/result.h"
#include "storage/pg_db.h"

namespace verbd::storage {

// The schema version this code writes; databases with a larger one are refused.
inline constexpr int kPgSchemaVersion = 4;

// The advisory lock key of migrations ("verbd" in ASCII, then 1).
inline constexpr std::int64_t kPgMigrationLock = 0x7665726264'01;

// Brings the database `conn` is connected to (`name`: for messages) to
// kPgSchemaVersion. Errors: kUnavailable when the database cannot be
// reached; kInvalid when it holds tables but no schema_version (not a verbd
// database) or has a newer version than this code knows (nothing is
// changed then); kInternal when a migration fails (rolled back).
Status pg_migrate(PgConn& conn, const std::string& name);

// The database's schema version (0: none yet).
Result<int> pg_schema_version(PgConn& conn);

}  // namespace verbd::storage
