// The schema of a verbd database file: its tables, versioned by PRAGMA
// user_version, and the migrations that bring an older file to the current
// version. Internal to SqliteStore (storage/sqlite_store.h).
//
// migrate() runs on the writer connection before any other use; all pending
// migrations run in one transaction with the version bump, so a file is
// either at its old version or at the current one.
#pragma once

#include <string>

#include "core/qual/result.h"
#include "storage/sqlite_db.h"

namespace verbd::storage {

// The schema version this code writes; files with a larger one are refused.
inline constexpr int kSchemaVersion = 9;

// Brings the file at `path` (open as `db`) to kSchemaVersion. Errors:
// kUnavailable when the file cannot be locked; kInvalid when it is not a
// SQLite database, holds someone else's tables (version 0 but not empty) or
// has a newer schema than kSchemaVersion (nothing is changed then);
// kInternal when a migration fails (rolled back).
Status migrate(SqliteDb& db, const std::string& path);

}  // namespace verbd::storage
