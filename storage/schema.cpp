#include "storage/schema.h"

#include <sqlite3.h>

#include "storage/codecs.h"
#include "storage/relational_codec.h"

namespace verbd::storage {

namespace {

// Schema migrations: migrations[i] takes a file from user_version i to i+1.
// All pending ones run in one transaction with the version bump.
//
// Planned tables, each added by its own migration when its issue is built:
//   streams(id, verb_id → verbs, state, cursor, created_at, updated_at)
// and further model kinds ("vfsm-positive", "vfsm-negative", "ml") as rows of
// `models`, which needs no migration.
const char* const kMigrations[] = {
    R"sql(
CREATE TABLE verbs (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL UNIQUE,
  roles       TEXT NOT NULL,            -- JSON array of role names, in order
  created_at  TEXT NOT NULL
) STRICT;

CREATE TABLE demonstrations (
  -- AUTOINCREMENT: ids are never reused, so page tokens and idempotency
  -- records never point at a different demonstration later.
  id            INTEGER PRIMARY KEY AUTOINCREMENT,
  verb_id       INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  source        TEXT NOT NULL CHECK (source IN ('teacher', 'robot')),
  label         TEXT CHECK (label IN ('success', 'violation', 'neither')),
  binding       TEXT NOT NULL,          -- JSON [[role, object], ...] in role order
  trace_format  TEXT NOT NULL,          -- states | fluents (| tracks)
  trace         TEXT NOT NULL,          -- the trace as uploaded (JSON)
  relational    TEXT NOT NULL,          -- its relational form (JSON, not lifted; a BLOB since 7)
  steps         INTEGER NOT NULL,
  fluents       INTEGER NOT NULL,
  scenario      TEXT,
  created_at    TEXT NOT NULL,
  updated_at    TEXT NOT NULL
) STRICT;
CREATE INDEX demonstrations_by_verb ON demonstrations(verb_id, id);

CREATE TABLE models (
  verb_id     INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  kind        TEXT NOT NULL,            -- signature (later: vfsm-positive, ...)
  version     INTEGER NOT NULL,         -- 1, 2, ...: +1 on every change
  body        TEXT NOT NULL,            -- the model's JSON
  updated_at  TEXT NOT NULL,
  PRIMARY KEY (verb_id, kind)
) STRICT;

-- The demonstrations the current version of each model was trained on.
CREATE TABLE model_training (
  verb_id           INTEGER NOT NULL,
  kind              TEXT NOT NULL,
  demonstration_id  INTEGER NOT NULL REFERENCES demonstrations(id) ON DELETE CASCADE,
  PRIMARY KEY (verb_id, kind, demonstration_id),
  FOREIGN KEY (verb_id, kind) REFERENCES models(verb_id, kind) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;

CREATE TABLE api_keys (
  name        TEXT PRIMARY KEY,
  sha256      TEXT NOT NULL UNIQUE,     -- hex SHA-256 of the secret
  scope       TEXT NOT NULL CHECK (scope IN ('read', 'write')),
  created_at  TEXT NOT NULL
) STRICT;

CREATE TABLE idempotency_keys (
  key          TEXT PRIMARY KEY,
  fingerprint  TEXT NOT NULL,           -- method, path and body hash of the first request
  kind         TEXT NOT NULL,           -- verb | demonstration | import
  ids          TEXT NOT NULL,           -- JSON array of the ids it created
  created_at   TEXT NOT NULL
) STRICT;
)sql",
    // 2: the history of every model: its version numbers and what each was
    // trained on (the bodies of past versions are not kept).
    R"sql(
CREATE TABLE model_versions (
  verb_id     INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  kind        TEXT NOT NULL,
  version     INTEGER NOT NULL,
  trained_on  TEXT NOT NULL,            -- JSON array of demonstration ids, ascending
  created_at  TEXT NOT NULL,
  PRIMARY KEY (verb_id, kind, version)
) STRICT, WITHOUT ROWID;
INSERT INTO model_versions(verb_id, kind, version, trained_on, created_at)
  SELECT m.verb_id, m.kind, m.version,
         (SELECT json_group_array(demonstration_id) FROM
            (SELECT demonstration_id FROM model_training t
             WHERE t.verb_id = m.verb_id AND t.kind = m.kind ORDER BY 1)),
         m.updated_at
  FROM models m;
)sql",
    // 3: scenario sets and execution jobs (issue #6 §5). A job keeps its
    // request, so that a restart can run it again, and its outcome.
    R"sql(
CREATE TABLE scenarios (
  id          INTEGER PRIMARY KEY AUTOINCREMENT,
  name        TEXT NOT NULL,
  scenarios   TEXT NOT NULL,            -- JSON array of scenarios (SI units, scenario_to_json)
  count       INTEGER NOT NULL,
  created_at  TEXT NOT NULL
) STRICT;

CREATE TABLE executions (
  id              INTEGER PRIMARY KEY AUTOINCREMENT,
  verb_id         INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  scenario_id     INTEGER NOT NULL REFERENCES scenarios(id),
  scenario_index  INTEGER NOT NULL,
  request         TEXT NOT NULL,        -- JSON: binding, planner and its options
  status          TEXT NOT NULL CHECK (status IN
                    ('queued', 'running', 'succeeded', 'failed', 'cancelled', 'interrupted')),
  attempts        INTEGER NOT NULL DEFAULT 1,
  result          TEXT,                 -- JSON: label, trajectory, planning time …
  error           TEXT,
  model_version   INTEGER,
  created_at      TEXT NOT NULL,
  started_at      TEXT,
  finished_at     TEXT
) STRICT;
CREATE INDEX executions_by_status ON executions(status, id);
CREATE INDEX executions_by_verb ON executions(verb_id, id);
)sql",
    // 4: teaching episodes (issue #7 §2c). An episode is an execution job
    // whose robot trace becomes a demonstration waiting for its label; the
    // job remembers it (not a foreign key: deleting the demonstration must
    // not make a restart store it again).
    R"sql(
ALTER TABLE executions ADD COLUMN episode INTEGER NOT NULL DEFAULT 0;
ALTER TABLE executions ADD COLUMN demonstration_id INTEGER;
CREATE INDEX executions_episodes ON executions(verb_id, episode, id);
)sql",
    // 5: idempotency keys expire (issue #17): the purge of expired ones
    // reads them oldest first, a bounded batch at a time (IF NOT EXISTS: a
    // file whose user_version was lowered by hand still migrates).
    R"sql(
CREATE INDEX IF NOT EXISTS idempotency_keys_by_age ON idempotency_keys(created_at);
)sql",
    // 6: training off the write path (issue #16). A write bumps its verb's
    // change counter instead of training; the trainer stores the models and
    // the counter they include (trained_through). model_training no longer
    // follows a deleted demonstration (its row stays until the next build,
    // which removes it: what the stored body was trained on). Each model
    // version stores its diff to the previous one instead of its whole
    // training set. Every verb with a labelled demonstration comes out
    // pending, so the first start rebuilds its models once.
    R"sql(
ALTER TABLE verbs ADD COLUMN changes INTEGER NOT NULL DEFAULT 0;
ALTER TABLE verbs ADD COLUMN trained_through INTEGER NOT NULL DEFAULT 0;
ALTER TABLE demonstrations ADD COLUMN labelled_change INTEGER NOT NULL DEFAULT 0;
CREATE INDEX demonstrations_by_change ON demonstrations(verb_id, labelled_change);

-- A deleted demonstration that was labelled success or violation, so that
-- an incremental training read sees it go; consumed by the build that
-- includes its change.
CREATE TABLE training_removals (
  verb_id           INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  change            INTEGER NOT NULL,
  demonstration_id  INTEGER NOT NULL,
  PRIMARY KEY (verb_id, change, demonstration_id)
) STRICT, WITHOUT ROWID;

CREATE TABLE model_training_v6 (
  verb_id           INTEGER NOT NULL,
  kind              TEXT NOT NULL,
  demonstration_id  INTEGER NOT NULL,
  PRIMARY KEY (verb_id, kind, demonstration_id),
  FOREIGN KEY (verb_id, kind) REFERENCES models(verb_id, kind) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;
INSERT INTO model_training_v6 SELECT verb_id, kind, demonstration_id FROM model_training;
DROP TABLE model_training;
ALTER TABLE model_training_v6 RENAME TO model_training;

CREATE TABLE model_versions_v6 (
  verb_id          INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  kind             TEXT NOT NULL,
  version          INTEGER NOT NULL,
  added            TEXT NOT NULL,       -- JSON array of demonstration ids, ascending: new since the previous version
  removed          TEXT NOT NULL,       -- JSON array of demonstration ids, ascending: gone since the previous version
  count            INTEGER NOT NULL,    -- demonstrations this version was trained on
  trained_through  INTEGER NOT NULL,    -- the verb's changes the build read (0: before this schema)
  created_at       TEXT NOT NULL,
  PRIMARY KEY (verb_id, kind, version)
) STRICT, WITHOUT ROWID;
INSERT INTO model_versions_v6(verb_id, kind, version, added, removed, count, trained_through, created_at)
  SELECT cur.verb_id, cur.kind, cur.version,
         (SELECT json_group_array(value) FROM
            (SELECT value FROM json_each(cur.trained_on) EXCEPT SELECT value FROM json_each(prev.trained_on)
             ORDER BY 1)),
         (SELECT json_group_array(value) FROM
            (SELECT value FROM json_each(prev.trained_on) EXCEPT SELECT value FROM json_each(cur.trained_on)
             ORDER BY 1)),
         json_array_length(cur.trained_on), 0, cur.created_at
  FROM model_versions cur
  LEFT JOIN model_versions prev ON prev.verb_id = cur.verb_id AND prev.kind = cur.kind
    AND prev.version = (SELECT MAX(p.version) FROM model_versions p
                        WHERE p.verb_id = cur.verb_id AND p.kind = cur.kind AND p.version < cur.version);
DROP TABLE model_versions;
ALTER TABLE model_versions_v6 RENAME TO model_versions;

UPDATE verbs SET changes = 1, trained_through = 0
  WHERE EXISTS (SELECT 1 FROM demonstrations d WHERE d.verb_id = verbs.id AND d.label IN ('success', 'violation'));
UPDATE demonstrations SET labelled_change = 1 WHERE label IN ('success', 'violation');
)sql",
    // 7: the relational form stored compactly (issue #16): a BLOB in the
    // binary form of storage/relational_codec.h instead of JSON text, so a
    // training read decodes it without a parser. SQLite cannot change a
    // column's type: a new column takes the converted rows
    // (verbd_relational_blob, registered by migrate()), the old one goes,
    // the new one takes its name. Nothing references the column, and the
    // table, its indexes and its AUTOINCREMENT counter stay as they are.
    R"sql(
ALTER TABLE demonstrations ADD COLUMN relational_v7 BLOB NOT NULL DEFAULT x'';
UPDATE demonstrations SET relational_v7 = verbd_relational_blob(id, relational);
ALTER TABLE demonstrations DROP COLUMN relational;
ALTER TABLE demonstrations RENAME COLUMN relational_v7 TO relational;
)sql",
    // 8: a verb's demonstrations counted by label (the verb view's
    // "labels", from the first index without reading rows: GET /v1/verbs/go
    // of 100 001 demonstrations in 17 ms instead of 53 ms, docs/results.md),
    // and listed by label, source or both (GET …/demonstrations?label=&
    // source=) in id order from the index of that filter, reading only the
    // rows of the page.
    R"sql(
CREATE INDEX demonstrations_by_label ON demonstrations(verb_id, label, id);
CREATE INDEX demonstrations_by_source ON demonstrations(verb_id, source, id);
CREATE INDEX demonstrations_by_label_source ON demonstrations(verb_id, label, source, id);
)sql",
    // 9: execution jobs claimed by workers with a lease (issue #20): who
    // holds a running job and until when (milliseconds since the epoch), a
    // client's cancel waiting for that worker, and the jobs' events stored
    // for readers in other processes (the PostgreSQL store's twin; the
    // SQLite daemon, one process, keeps its logs in memory).
    R"sql(
ALTER TABLE executions ADD COLUMN worker TEXT;
ALTER TABLE executions ADD COLUMN lease_until INTEGER;
ALTER TABLE executions ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0;
CREATE INDEX executions_by_worker ON executions(worker) WHERE worker IS NOT NULL;
CREATE TABLE execution_events (
  execution_id  INTEGER NOT NULL REFERENCES executions(id) ON DELETE CASCADE,
  id            INTEGER NOT NULL,       -- 1, 2, … per job, across its attempts
  event         TEXT NOT NULL,
  data          TEXT NOT NULL,          -- one JSON text
  PRIMARY KEY (execution_id, id)
) STRICT, WITHOUT ROWID;
)sql",
};
constexpr int kMigrationCount = static_cast<int>(sizeof(kMigrations) / sizeof(kMigrations[0]));
static_assert(kMigrationCount == kSchemaVersion);

// verbd_relational_blob(id, json): demonstration `id`'s relational form, in
// JSON text, as a blob in the binary form. A row that does not decode fails
// the migration (the file stays at its version) with a message naming it:
// converting it to anything else would silently change its verb's models.
void relational_blob_function(sqlite3_context* ctx, int, sqlite3_value** argv) {
  const auto* text = reinterpret_cast<const char*>(sqlite3_value_text(argv[1]));
  const auto n = static_cast<std::size_t>(sqlite3_value_bytes(argv[1]));
  auto trace = relational_from_json(text == nullptr ? std::string{} : std::string(text, n));
  if (!trace) {
    const auto message = "demonstration " + std::to_string(sqlite3_value_int64(argv[0])) + ": " +
                         trace.error().message;
    sqlite3_result_error(ctx, message.c_str(), static_cast<int>(message.size()));
    return;
  }
  const auto blob = relational_to_blob(*trace);
  sqlite3_result_blob64(ctx, blob.data(), blob.size(), SQLITE_TRANSIENT);
}

}  // namespace

Status migrate(SqliteDb& db, const std::string& path) {
  std::string error;
  if (!db.exec("BEGIN IMMEDIATE", &error)) {
    return Error{ErrorCode::kUnavailable, "cannot lock " + path + ": " + error, "db"};
  }
  int version = 0;
  {
    auto q = db.query("PRAGMA user_version");
    if (!q.step()) {
      db.exec("ROLLBACK", nullptr);
      return Error{ErrorCode::kInvalid, path + " is not a SQLite database: " + q.error().value_or(""), "db"};
    }
    version = static_cast<int>(q.int64(0));
  }
  if (version > kSchemaVersion) {
    db.exec("ROLLBACK", nullptr);
    return Error{ErrorCode::kInvalid,
                 path + " has schema version " + std::to_string(version) + ", newer than this verbd knows (" +
                     std::to_string(kSchemaVersion) + "): upgrade verbd or use another file",
                 "db"};
  }
  if (version == 0) {
    // A file without our schema must also be empty: never migrate someone else's database.
    auto q = db.query("SELECT count(*) FROM sqlite_schema");
    if (!q.step() || q.int64(0) != 0) {
      db.exec("ROLLBACK", nullptr);
      return Error{ErrorCode::kInvalid, path + " holds tables but is not a verbd database", "db"};
    }
  }
  // DIRECTONLY: only the migration's own SQL may call it, never a view or a trigger.
  if (sqlite3_create_function_v2(db.handle(), "verbd_relational_blob", 2,
                                 SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_DIRECTONLY, nullptr,
                                 relational_blob_function, nullptr, nullptr, nullptr) != SQLITE_OK) {
    db.exec("ROLLBACK", nullptr);
    return Error{ErrorCode::kInternal, "cannot register the migration's functions: " + db.errmsg(), "db"};
  }
  for (int v = version; v < kSchemaVersion; ++v) {
    if (!db.exec(kMigrations[v], &error)) {
      db.exec("ROLLBACK", nullptr);
      return Error{ErrorCode::kInternal, "migration to version " + std::to_string(v + 1) + " failed: " + error, "db"};
    }
  }
  if (!db.exec("PRAGMA user_version=" + std::to_string(kSchemaVersion), &error) ||
      !db.exec("COMMIT", &error)) {
    db.exec("ROLLBACK", nullptr);
    return Error{ErrorCode::kInternal, "migration commit failed: " + error, "db"};
  }
  return Status::Ok();
}

}  // namespace verbd::storage
