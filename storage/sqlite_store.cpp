#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <nlohmann/json.hpp>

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
  relational    TEXT NOT NULL,          -- its relational form (JSON, not lifted)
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
};
constexpr int kMigrationCount = static_cast<int>(sizeof(kMigrations) / sizeof(kMigrations[0]));
static_assert(kMigrationCount == SqliteStore::kSchemaVersion);

std::string now_rfc3339() {
  const auto now = std::chrono::system_clock::now();
  const auto t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

StoreError internal(const std::string& what, const std::string& detail) {
  return {StoreCode::kInternal, what + ": " + detail, ""};
}

StoreError from_query(const Query& q, const std::string& what) {
  const int rc = q.result_code() & 0xff;
  if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
    return {StoreCode::kUnavailable, "the database is busy; retry later", ""};
  }
  if (rc == SQLITE_FULL || rc == SQLITE_IOERR || rc == SQLITE_CANTOPEN) {
    return {StoreCode::kUnavailable, "the database cannot be written: " + q.error().value_or(""), ""};
  }
  return internal(what, q.error().value_or("unknown error"));
}

std::string roles_json(const std::vector<std::string>& roles) { return nlohmann::json(roles).dump(); }

std::vector<std::string> parse_roles(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  std::vector<std::string> roles;
  if (j.is_array())
    for (const auto& r : j)
      if (r.is_string()) roles.push_back(r.get<std::string>());
  return roles;
}

std::string binding_json(const RoleBinding& b) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [role, object] : b) j.push_back(nlohmann::json::array({role, object}));
  return j.dump();
}

RoleBinding parse_binding(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  RoleBinding b;
  if (j.is_array())
    for (const auto& p : j)
      if (p.is_array() && p.size() == 2 && p[0].is_string() && p[1].is_string())
        b.emplace_back(p[0].get<std::string>(), p[1].get<std::string>());
  return b;
}

std::string ids_json(const std::vector<std::int64_t>& ids) { return nlohmann::json(ids).dump(); }

constexpr const char* kDemoColumns =
    "d.id, v.name, d.source, d.label, d.binding, d.trace_format, d.steps, d.fluents, d.scenario, "
    "d.created_at, d.updated_at";

Demonstration demo_from_row(const Query& q) {
  Demonstration d;
  d.id = q.int64(0);
  d.verb = q.text(1);
  d.source = parse_source(q.text(2)).value_or(Source::kTeacher);
  if (!q.is_null(3)) d.label = parse_label(q.text(3));
  d.binding = parse_binding(q.text(4));
  d.trace_format = q.text(5);
  d.steps = static_cast<std::int32_t>(q.int64(6));
  d.fluents = q.int64(7);
  if (!q.is_null(8)) d.scenario = q.text(8);
  d.created_at = q.text(9);
  d.updated_at = q.text(10);
  return d;
}

}  // namespace

std::string_view source_name(Source s) { return s == Source::kTeacher ? "teacher" : "robot"; }
std::optional<Source> parse_source(std::string_view s) {
  if (s == "teacher") return Source::kTeacher;
  if (s == "robot") return Source::kRobot;
  return std::nullopt;
}
std::string_view label_name(Label l) {
  switch (l) {
    case Label::kSuccess: return "success";
    case Label::kViolation: return "violation";
    case Label::kNeither: return "neither";
  }
  return "neither";
}
std::optional<Label> parse_label(std::string_view s) {
  if (s == "success") return Label::kSuccess;
  if (s == "violation") return Label::kViolation;
  if (s == "neither") return Label::kNeither;
  return std::nullopt;
}

std::string_view job_status_name(JobStatus s) {
  switch (s) {
    case JobStatus::kQueued: return "queued";
    case JobStatus::kRunning: return "running";
    case JobStatus::kSucceeded: return "succeeded";
    case JobStatus::kFailed: return "failed";
    case JobStatus::kCancelled: return "cancelled";
    case JobStatus::kInterrupted: return "interrupted";
  }
  return "failed";
}
std::optional<JobStatus> parse_job_status(std::string_view s) {
  for (auto st : kJobStatuses)
    if (job_status_name(st) == s) return st;
  return std::nullopt;
}
bool job_finished(JobStatus s) {
  return s == JobStatus::kSucceeded || s == JobStatus::kFailed || s == JobStatus::kCancelled;
}

// ---------------------------------------------------------------- readers

class SqliteStore::Reader {
 public:
  Reader(SqliteStore* store, std::unique_ptr<SqliteDb> db) : store_(store), db_(std::move(db)) {}
  Reader(Reader&& o) noexcept : store_(o.store_), db_(std::move(o.db_)) {}
  ~Reader() {
    if (db_) {
      std::lock_guard lock(store_->pool_mu_);
      store_->idle_readers_.push_back(std::move(db_));
    }
  }
  SqliteDb* get() const { return db_.get(); }
  SqliteDb* operator->() const { return db_.get(); }
  explicit operator bool() const { return db_ != nullptr; }

 private:
  SqliteStore* store_;
  std::unique_ptr<SqliteDb> db_;
};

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
  auto db = SqliteDb::open(options_.path, false, options_.busy_timeout_ms, &error);
  if (db) db->exec("PRAGMA query_only=ON;", nullptr);
  return Reader(this, std::move(db));
}

#define VERBD_READER(name)                                                                 \
  Reader name = reader();                                                                  \
  if (!name) return StoreError{StoreCode::kUnavailable, "cannot open a read connection", ""}

// ---------------------------------------------------------------- open

SqliteStore::SqliteStore(SqliteOptions options, std::unique_ptr<SqliteDb> writer)
    : options_(std::move(options)), writer_(std::move(writer)), writer_thread_([this] { writer_loop(); }) {}

SqliteStore::~SqliteStore() {
  {
    std::lock_guard lock(queue_mu_);
    stopping_ = true;
  }
  queue_cv_.notify_all();
  writer_thread_.join();
}

void SqliteStore::writer_loop() {
  for (;;) {
    std::function<void()>* job = nullptr;
    {
      std::unique_lock lock(queue_mu_);
      queue_cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and every queued write is done
      job = queue_.front();
      queue_.pop_front();
    }
    (*job)();
  }
}

void SqliteStore::on_writer(const std::function<void()>& job) {
  std::mutex done_mu;
  std::condition_variable done_cv;
  bool done = false;
  std::function<void()> wrapped = [&] {
    job();
    std::lock_guard lock(done_mu);
    done = true;
    done_cv.notify_one();
  };
  {
    std::lock_guard lock(queue_mu_);
    queue_.push_back(&wrapped);
  }
  queue_cv_.notify_one();
  std::unique_lock lock(done_mu);
  done_cv.wait(lock, [&] { return done; });
}

StoreResult<std::unique_ptr<SqliteStore>> SqliteStore::open(const SqliteOptions& options) {
  std::string error;
  auto db = SqliteDb::open(options.path, true, options.busy_timeout_ms, &error);
  if (!db) return StoreError{StoreCode::kUnavailable, error, "db"};
  {
    auto q = db->query("PRAGMA journal_mode=WAL");
    if (!q.step() || q.text(0) != "wal") {
      return StoreError{StoreCode::kInvalid,
                        options.path + " is not a database verbd can use (journal_mode=WAL failed: " +
                            q.error().value_or(q.text(0)) + ")",
                        "db"};
    }
  }
  if (!db->exec("BEGIN IMMEDIATE", &error)) {
    return StoreError{StoreCode::kUnavailable, "cannot lock " + options.path + ": " + error, "db"};
  }
  int version = 0;
  {
    auto q = db->query("PRAGMA user_version");
    if (!q.step()) {
      db->exec("ROLLBACK", nullptr);
      return StoreError{StoreCode::kInvalid, options.path + " is not a SQLite database: " + q.error().value_or(""), "db"};
    }
    version = static_cast<int>(q.int64(0));
  }
  if (version > kSchemaVersion) {
    db->exec("ROLLBACK", nullptr);
    return StoreError{StoreCode::kInvalid,
                      options.path + " has schema version " + std::to_string(version) +
                          ", newer than this verbd knows (" + std::to_string(kSchemaVersion) +
                          "): upgrade verbd or use another file",
                      "db"};
  }
  if (version == 0) {
    // A file without our schema must also be empty: never migrate someone else's database.
    auto q = db->query("SELECT count(*) FROM sqlite_schema");
    if (!q.step() || q.int64(0) != 0) {
      db->exec("ROLLBACK", nullptr);
      return StoreError{StoreCode::kInvalid, options.path + " holds tables but is not a verbd database", "db"};
    }
  }
  for (int v = version; v < kSchemaVersion; ++v) {
    if (!db->exec(kMigrations[v], &error)) {
      db->exec("ROLLBACK", nullptr);
      return StoreError{StoreCode::kInternal, "migration to version " + std::to_string(v + 1) + " failed: " + error, "db"};
    }
  }
  if (!db->exec("PRAGMA user_version=" + std::to_string(kSchemaVersion), &error) ||
      !db->exec("COMMIT", &error)) {
    db->exec("ROLLBACK", nullptr);
    return StoreError{StoreCode::kInternal, "migration commit failed: " + error, "db"};
  }
  auto store = std::unique_ptr<SqliteStore>(new SqliteStore(options, std::move(db)));
  // Files written before Verb FSMs were stored: train them once, now.
  auto backfill = store->write<Done>([&](SqliteDb& w) -> StoreResult<Done> {
    auto q = w.query(
        "SELECT DISTINCT d.verb_id FROM demonstrations d WHERE d.label IN ('success', 'violation') AND NOT EXISTS "
        "(SELECT 1 FROM models m WHERE m.verb_id = d.verb_id AND m.kind = 'vfsm-positive') ORDER BY 1");
    std::vector<std::int64_t> ids;
    while (q.step()) ids.push_back(q.int64(0));
    if (q.error()) return from_query(q, "finding verbs without Verb FSMs");
    for (auto id : ids) {
      auto r = store->rebuild_vfsms(w, id);
      if (!r) return r;
    }
    return Done{};
  });
  if (!backfill) return backfill.error();
  return store;
}

// ---------------------------------------------------------------- writes

template <typename T, typename F>
StoreResult<T> SqliteStore::write(F&& body, bool job_only) {
  std::optional<StoreResult<T>> out;
  on_writer([&] { out.emplace(write_here<T>(body, job_only)); });
  return std::move(*out);
}

template <typename T, typename F>
StoreResult<T> SqliteStore::write_here(F& body, bool job_only) {
  std::string error;
  if (!writer_->exec("BEGIN IMMEDIATE", &error)) {
    return StoreError{StoreCode::kUnavailable, "the database is busy: " + error, ""};
  }
  touched_.clear();
  StoreResult<T> result = body(*writer_);
  if (result.ok() && writer_->exec("COMMIT", &error)) {
    if (!job_only) generation_.fetch_add(1, std::memory_order_acq_rel);
    touched_.clear();
    return result;
  }
  writer_->exec("ROLLBACK", nullptr);
  // The cached signatures changed in this transaction no longer match the file.
  for (auto id : touched_) signatures_.erase(id);
  touched_.clear();
  if (result.ok()) return StoreError{StoreCode::kUnavailable, "commit failed: " + error, ""};
  return result;
}

StoreResult<Verb> SqliteStore::verb_row(SqliteDb& db, const std::string& name) {
  auto q = db.query(
      "SELECT id, name, roles, created_at, (SELECT count(*) FROM demonstrations d WHERE d.verb_id = v.id) "
      "FROM verbs v WHERE name = ?1");
  q.bind(1, name);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading verb");
    return StoreError{StoreCode::kNotFound, "no verb named '" + name + "'", "verb"};
  }
  return Verb{q.int64(0), q.text(1), parse_roles(q.text(2)), q.text(3), q.int64(4)};
}

StoreResult<Done> SqliteStore::claim_idempotency(SqliteDb& db, const IdempotencyKey& idem,
                                                 const std::string& kind,
                                                 const std::vector<std::int64_t>& ids) {
  auto q = db.query(
      "INSERT INTO idempotency_keys(key, fingerprint, kind, ids, created_at) VALUES (?1, ?2, ?3, ?4, ?5) "
      "ON CONFLICT(key) DO NOTHING");
  q.bind(1, idem.key).bind(2, idem.fingerprint).bind(3, kind).bind(4, ids_json(ids)).bind(5, now_rfc3339());
  if (!q.run()) return from_query(q, "recording idempotency key");
  if (db.changes() == 0) return StoreError{StoreCode::kReplay, "idempotency key already used", "Idempotency-Key"};
  return Done{};
}

StoreResult<Verb> SqliteStore::create_verb(const std::string& name, const std::vector<std::string>& roles,
                                           const std::optional<IdempotencyKey>& idem) {
  return write<Verb>([&](SqliteDb& db) -> StoreResult<Verb> {
    auto q = db.query("INSERT INTO verbs(name, roles, created_at) VALUES (?1, ?2, ?3) ON CONFLICT(name) DO NOTHING");
    q.bind(1, name).bind(2, roles_json(roles)).bind(3, now_rfc3339());
    if (!q.run()) return from_query(q, "creating verb");
    if (db.changes() == 0) {
      return StoreError{StoreCode::kConflict, "a verb named '" + name + "' already exists", "name"};
    }
    const auto id = db.last_insert_rowid();
    if (idem) {
      auto c = claim_idempotency(db, *idem, "verb", {id});
      if (!c) return c.error();
    }
    return verb_row(db, name);
  });
}

StoreResult<Done> SqliteStore::delete_verb(const std::string& name) {
  return write<Done>([&](SqliteDb& db) -> StoreResult<Done> {
    auto v = verb_row(db, name);
    if (!v) return v.error();
    auto q = db.query("DELETE FROM verbs WHERE id = ?1");
    q.bind(1, v->id);
    if (!q.run()) return from_query(q, "deleting verb");
    signatures_.erase(v->id);
    touched_.push_back(v->id);
    return Done{};
  });
}

StoreResult<Done> SqliteStore::insert_demo(SqliteDb& db, const Verb& verb, const NewDemonstration& demo,
                                           std::int64_t* id) {
  for (const auto& [role, object] : demo.binding) {
    if (std::find(verb.roles.begin(), verb.roles.end(), role) == verb.roles.end()) {
      return StoreError{StoreCode::kInvalid,
                        "'" + role + "' is not a role of verb '" + verb.name + "' (roles: " +
                            roles_json(verb.roles) + ")",
                        "binding." + role};
    }
  }
  // Store the binding in the verb's role order.
  RoleBinding ordered;
  for (const auto& r : verb.roles)
    for (const auto& p : demo.binding)
      if (p.first == r) ordered.push_back(p);
  const auto now = now_rfc3339();
  auto q = db.query(
      "INSERT INTO demonstrations(verb_id, source, label, binding, trace_format, trace, relational, steps, "
      "fluents, scenario, created_at, updated_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?11)");
  q.bind(1, verb.id).bind(2, source_name(demo.source));
  if (demo.label) q.bind(3, label_name(*demo.label)); else q.bind_null(3);
  q.bind(4, binding_json(ordered)).bind(5, demo.trace_format).bind(6, demo.trace_json)
      .bind(7, relational_to_json(demo.relational)).bind(8, std::int64_t{demo.relational.length})
      .bind(9, static_cast<std::int64_t>(demo.relational.fluents.size())).bind_opt(10, demo.scenario).bind(11, now);
  if (!q.run()) return from_query(q, "storing demonstration");
  *id = db.last_insert_rowid();
  return Done{};
}

StoreResult<Signature*> SqliteStore::cached_signature(SqliteDb& db, std::int64_t verb_id) {
  auto it = signatures_.find(verb_id);
  if (it != signatures_.end()) return &it->second;
  auto q = db.query("SELECT body FROM models WHERE verb_id = ?1 AND kind = 'signature'");
  q.bind(1, verb_id);
  Signature sig(default_signature_options());
  if (q.step()) {
    auto j = nlohmann::json::parse(q.text(0), nullptr, false);
    auto parsed = Signature::from_json(j, writer_symbols_);
    if (!parsed) return internal("stored signature of verb " + std::to_string(verb_id), parsed.error().describe());
    sig = std::move(parsed).value();
  } else if (q.error()) {
    return from_query(q, "reading signature");
  }
  return &signatures_.emplace(verb_id, std::move(sig)).first->second;
}

StoreResult<Done> SqliteStore::write_signature(SqliteDb& db, std::int64_t verb_id, const Signature& sig,
                                               const std::vector<std::int64_t>* added_ids, bool replace_all) {
  touched_.push_back(verb_id);
  if (sig.count() == 0) {
    auto q = db.query("DELETE FROM models WHERE verb_id = ?1 AND kind = 'signature'");
    q.bind(1, verb_id);
    if (!q.run()) return from_query(q, "deleting signature");
    return Done{};
  }
  // The next version continues the history, also after the model was
  // deleted (every demonstration gone) and trained anew.
  auto q = db.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES (?1, 'signature', "
      "1 + (SELECT COALESCE(MAX(version), 0) FROM model_versions WHERE verb_id = ?1 AND kind = 'signature'), "
      "?2, ?3) "
      "ON CONFLICT(verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at");
  const std::string now = now_rfc3339();
  q.bind(1, verb_id).bind(2, sig.to_json(writer_symbols_).dump()).bind(3, now);
  if (!q.run()) return from_query(q, "writing signature");
  if (replace_all) {
    auto del = db.query("DELETE FROM model_training WHERE verb_id = ?1 AND kind = 'signature'");
    del.bind(1, verb_id);
    if (!del.run()) return from_query(del, "clearing training set");
  }
  if (added_ids != nullptr) {
    for (auto id : *added_ids) {
      auto ins = db.query("INSERT INTO model_training(verb_id, kind, demonstration_id) VALUES (?1, 'signature', ?2)");
      ins.bind(1, verb_id).bind(2, id);
      if (!ins.run()) return from_query(ins, "recording training set");
    }
  }
  auto hist = db.query(
      "INSERT INTO model_versions(verb_id, kind, version, trained_on, created_at) "
      "SELECT ?1, 'signature', m.version, "
      "(SELECT json_group_array(demonstration_id) FROM (SELECT demonstration_id FROM model_training "
      " WHERE verb_id = ?1 AND kind = 'signature' ORDER BY 1)), ?2 "
      "FROM models m WHERE m.verb_id = ?1 AND m.kind = 'signature'");
  hist.bind(1, verb_id).bind(2, now);
  if (!hist.run()) return from_query(hist, "recording the model's version");
  return Done{};
}

StoreResult<Done> SqliteStore::train_incremental(
    SqliteDb& db, const Verb& verb, const std::vector<std::pair<std::int64_t, RelationalTrace>>& lifted) {
  if (lifted.empty()) return Done{};
  auto sig = cached_signature(db, verb.id);
  if (!sig) return sig.error();
  touched_.push_back(verb.id);
  std::vector<std::int64_t> ids;
  for (const auto& [id, trace] : lifted) {
    (*sig)->update(sequence_of(trace, writer_symbols_));
    ids.push_back(id);
  }
  return write_signature(db, verb.id, **sig, &ids, false);
}

StoreResult<Done> SqliteStore::retrain(SqliteDb& db, std::int64_t verb_id) {
  auto q = db.query(
      "SELECT id, binding, relational FROM demonstrations WHERE verb_id = ?1 AND label = 'success' ORDER BY id");
  q.bind(1, verb_id);
  std::vector<RelationalTrace> lifted;
  std::vector<std::int64_t> ids;
  while (q.step()) {
    auto rel = relational_from_json(q.text(2));
    if (!rel) return internal("stored demonstration " + std::to_string(q.int64(0)), rel.error().describe());
    lifted.push_back(lift(*rel, parse_binding(q.text(1))));
    ids.push_back(q.int64(0));
  }
  if (q.error()) return from_query(q, "reading training traces");
  touched_.push_back(verb_id);
  Signature sig = train_signature(lifted, writer_symbols_);
  auto w = write_signature(db, verb_id, sig, &ids, true);
  if (!w) return w;
  signatures_.insert_or_assign(verb_id, std::move(sig));
  return Done{};
}

StoreResult<Done> SqliteStore::write_model(SqliteDb& db, std::int64_t verb_id, const std::string& kind,
                                           const std::string& body, const std::vector<std::int64_t>& ids) {
  {
    // Unchanged training set: keep the version (training is deterministic).
    auto cur = db.query("SELECT 1 FROM models WHERE verb_id = ?1 AND kind = ?2");
    cur.bind(1, verb_id).bind(2, kind);
    const bool exists = cur.step();
    if (cur.error()) return from_query(cur, "reading model");
    if (exists) {
      std::vector<std::int64_t> have;
      auto t = db.query("SELECT demonstration_id FROM model_training WHERE verb_id = ?1 AND kind = ?2 ORDER BY 1");
      t.bind(1, verb_id).bind(2, kind);
      while (t.step()) have.push_back(t.int64(0));
      if (t.error()) return from_query(t, "reading training set");
      if (have == ids) return Done{};
    }
  }
  const std::string now = now_rfc3339();
  auto q = db.query(
      "INSERT INTO models(verb_id, kind, version, body, updated_at) VALUES (?1, ?2, "
      "1 + (SELECT COALESCE(MAX(version), 0) FROM model_versions WHERE verb_id = ?1 AND kind = ?2), ?3, ?4) "
      "ON CONFLICT(verb_id, kind) DO UPDATE SET version = excluded.version, body = excluded.body, "
      "updated_at = excluded.updated_at");
  q.bind(1, verb_id).bind(2, kind).bind(3, body).bind(4, now);
  if (!q.run()) return from_query(q, "writing " + kind);
  auto del = db.query("DELETE FROM model_training WHERE verb_id = ?1 AND kind = ?2");
  del.bind(1, verb_id).bind(2, kind);
  if (!del.run()) return from_query(del, "clearing training set");
  for (auto id : ids) {
    auto ins = db.query("INSERT INTO model_training(verb_id, kind, demonstration_id) VALUES (?1, ?2, ?3)");
    ins.bind(1, verb_id).bind(2, kind).bind(3, id);
    if (!ins.run()) return from_query(ins, "recording training set");
  }
  auto hist = db.query(
      "INSERT INTO model_versions(verb_id, kind, version, trained_on, created_at) "
      "SELECT ?1, ?2, version, ?3, ?4 FROM models WHERE verb_id = ?1 AND kind = ?2");
  hist.bind(1, verb_id).bind(2, kind).bind(3, ids_json(ids)).bind(4, now);
  if (!hist.run()) return from_query(hist, "recording the model's version");
  return Done{};
}

StoreResult<Done> SqliteStore::rebuild_vfsms(SqliteDb& db, std::int64_t verb_id) {
  auto q = db.query(
      "SELECT id, binding, relational, label FROM demonstrations "
      "WHERE verb_id = ?1 AND label IN ('success', 'violation') ORDER BY id");
  q.bind(1, verb_id);
  std::vector<RelationalTrace> pos, neg;
  std::vector<std::int64_t> pos_ids, neg_ids;
  while (q.step()) {
    auto rel = relational_from_json(q.text(2));
    if (!rel) return internal("stored demonstration " + std::to_string(q.int64(0)), rel.error().describe());
    const bool success = q.text(3) == "success";
    (success ? pos : neg).push_back(lift(*rel, parse_binding(q.text(1))));
    (success ? pos_ids : neg_ids).push_back(q.int64(0));
  }
  if (q.error()) return from_query(q, "reading training traces");
  if (pos.empty() && neg.empty()) {
    auto d = db.query("DELETE FROM models WHERE verb_id = ?1 AND kind IN ('vfsm-positive', 'vfsm-negative')");
    d.bind(1, verb_id);
    if (!d.run()) return from_query(d, "deleting vfsm");
    return Done{};
  }
  auto p = write_model(db, verb_id, "vfsm-positive", train_vfsm_body(pos, writer_symbols_).dump(), pos_ids);
  if (!p) return p;
  return write_model(db, verb_id, "vfsm-negative", train_vfsm_body(neg, writer_symbols_, true).dump(), neg_ids);
}

StoreResult<Demonstration> SqliteStore::add_demonstration(const std::string& verb, const NewDemonstration& demo,
                                                          const std::optional<IdempotencyKey>& idem) {
  auto ids = add_demonstrations(verb, {demo}, idem);
  if (!ids) return ids.error();
  return get_demonstration(ids->front(), false);
}

StoreResult<std::vector<std::int64_t>> SqliteStore::add_demonstrations(
    const std::string& verb, const std::vector<NewDemonstration>& demos, const std::optional<IdempotencyKey>& idem) {
  using Ids = std::vector<std::int64_t>;
  return write<Ids>([&](SqliteDb& db) -> StoreResult<Ids> {
    auto v = verb_row(db, verb);
    if (!v) return v.error();
    Ids ids;
    std::vector<std::pair<std::int64_t, RelationalTrace>> successes;
    bool labelled = false;
    for (const auto& d : demos) {
      labelled = labelled || d.label == Label::kSuccess || d.label == Label::kViolation;
      std::int64_t id = 0;
      auto ins = insert_demo(db, *v, d, &id);
      if (!ins) return ins.error();
      ids.push_back(id);
      if (d.label == Label::kSuccess) successes.emplace_back(id, lift(d.relational, d.binding));
    }
    if (idem) {
      auto c = claim_idempotency(db, *idem, demos.size() == 1 ? "demonstration" : "import", ids);
      if (!c) return c.error();
    }
    auto t = train_incremental(db, *v, successes);
    if (!t) return t.error();
    if (labelled) {
      auto m = rebuild_vfsms(db, v->id);
      if (!m) return m.error();
    }
    return ids;
  });
}

StoreResult<Done> SqliteStore::delete_demonstration(std::int64_t id) {
  return write<Done>([&](SqliteDb& db) -> StoreResult<Done> {
    auto q = db.query("DELETE FROM demonstrations WHERE id = ?1 RETURNING verb_id, label");
    q.bind(1, id);
    if (!q.step()) {
      if (q.error()) return from_query(q, "deleting demonstration");
      return StoreError{StoreCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    }
    const auto verb_id = q.int64(0);
    const bool was_success = !q.is_null(1) && q.text(1) == "success";
    const bool was_violation = !q.is_null(1) && q.text(1) == "violation";
    q.run();
    if (q.error()) return from_query(q, "deleting demonstration");
    if (was_success) {
      auto r = retrain(db, verb_id);
      if (!r) return r;
    }
    if (was_success || was_violation) return rebuild_vfsms(db, verb_id);
    return Done{};
  });
}

StoreResult<Demonstration> SqliteStore::set_label(std::int64_t id, std::optional<Label> label) {
  auto w = write<Done>([&](SqliteDb& db) -> StoreResult<Done> {
    auto q = db.query("SELECT verb_id, label FROM demonstrations WHERE id = ?1");
    q.bind(1, id);
    if (!q.step()) {
      if (q.error()) return from_query(q, "reading demonstration");
      return StoreError{StoreCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
    }
    const auto verb_id = q.int64(0);
    const bool was_success = !q.is_null(1) && q.text(1) == "success";
    const bool was_violation = !q.is_null(1) && q.text(1) == "violation";
    const bool is_success = label == Label::kSuccess;
    const bool is_violation = label == Label::kViolation;
    auto u = db.query("UPDATE demonstrations SET label = ?2, updated_at = ?3 WHERE id = ?1");
    u.bind(1, id);
    if (label) u.bind(2, label_name(*label)); else u.bind_null(2);
    u.bind(3, now_rfc3339());
    if (!u.run()) return from_query(u, "relabelling demonstration");
    if (was_success != is_success) {
      auto r = retrain(db, verb_id);
      if (!r) return r;
    }
    if (was_success != is_success || was_violation != is_violation) return rebuild_vfsms(db, verb_id);
    return Done{};
  });
  if (!w) return w.error();
  return get_demonstration(id, false);
}

StoreResult<Done> SqliteStore::replace_api_keys(const std::vector<ApiKey>& keys) {
  return write<Done>([&](SqliteDb& db) -> StoreResult<Done> {
    auto d = db.query("DELETE FROM api_keys");
    if (!d.run()) return from_query(d, "replacing api keys");
    const auto now = now_rfc3339();
    for (const auto& k : keys) {
      auto q = db.query("INSERT INTO api_keys(name, sha256, scope, created_at) VALUES (?1, ?2, ?3, ?4)");
      q.bind(1, k.name).bind(2, k.sha256_hex).bind(3, k.can_write ? "write" : "read").bind(4, now);
      if (!q.run()) {
        return StoreError{StoreCode::kInvalid, "api key '" + k.name + "': " + q.error().value_or(""), "api_keys"};
      }
    }
    return Done{};
  });
}

// ---------------------------------------------------------------- reads

StoreResult<std::vector<Verb>> SqliteStore::list_verbs() {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT id, name, roles, created_at, (SELECT count(*) FROM demonstrations d WHERE d.verb_id = v.id) "
      "FROM verbs v ORDER BY name");
  std::vector<Verb> out;
  while (q.step()) out.push_back({q.int64(0), q.text(1), parse_roles(q.text(2)), q.text(3), q.int64(4)});
  if (q.error()) return from_query(q, "listing verbs");
  return out;
}

StoreResult<Verb> SqliteStore::get_verb(const std::string& name) {
  VERBD_READER(r);
  return verb_row(*r.get(), name);
}

StoreResult<Verb> SqliteStore::get_verb_by_id(std::int64_t id) {
  VERBD_READER(r);
  auto q = r->query("SELECT name FROM verbs WHERE id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading verb");
    return StoreError{StoreCode::kNotFound, "no verb " + std::to_string(id), "verb"};
  }
  return verb_row(*r.get(), q.text(0));
}

StoreResult<DemonstrationPage> SqliteStore::list_demonstrations(const std::string& verb, const Page& page) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query(std::string("SELECT ") + kDemoColumns +
                    " FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE d.verb_id = ?1 AND d.id > ?2 "
                    "ORDER BY d.id LIMIT ?3");
  q.bind(1, v->id).bind(2, page.after_id).bind(3, std::int64_t{page.size} + 1);
  DemonstrationPage out;
  while (q.step()) out.items.push_back(demo_from_row(q));
  if (q.error()) return from_query(q, "listing demonstrations");
  if (out.items.size() > static_cast<std::size_t>(page.size)) {
    out.items.pop_back();
    out.next_after_id = out.items.back().id;
  }
  return out;
}

StoreResult<Demonstration> SqliteStore::get_demonstration(std::int64_t id, bool with_trace) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kDemoColumns +
                    ", d.trace, d.relational FROM demonstrations d JOIN verbs v ON v.id = d.verb_id WHERE d.id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading demonstration");
    return StoreError{StoreCode::kNotFound, "no demonstration " + std::to_string(id), "id"};
  }
  Demonstration d = demo_from_row(q);
  if (with_trace) {
    d.trace_json = q.text(11);
    auto rel = relational_from_json(q.text(12));
    if (!rel) return internal("stored demonstration " + std::to_string(id), rel.error().describe());
    d.relational = std::move(rel).value();
  }
  return d;
}

StoreResult<Model> SqliteStore::get_model(const std::string& verb, const std::string& kind) {
  VERBD_READER(r);
  // One read transaction so that the body and its training set agree.
  if (!r->exec("BEGIN", nullptr)) return StoreError{StoreCode::kUnavailable, r->errmsg(), ""};
  struct End {
    SqliteDb* db;
    ~End() { db->exec("COMMIT", nullptr); }
  } end{r.get()};
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query("SELECT version, body, updated_at FROM models WHERE verb_id = ?1 AND kind = ?2");
  q.bind(1, v->id).bind(2, kind);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading model");
    return StoreError{StoreCode::kNotFound,
                      "verb '" + verb + "' has no " + kind + " yet: upload a demonstration labelled success", "kind"};
  }
  Model m{verb, kind, q.int64(0), q.text(1), {}, q.text(2)};
  auto t = r->query("SELECT demonstration_id FROM model_training WHERE verb_id = ?1 AND kind = ?2 ORDER BY 1");
  t.bind(1, v->id).bind(2, kind);
  while (t.step()) m.trained_on.push_back(t.int64(0));
  if (t.error()) return from_query(t, "reading training set");
  return m;
}

StoreResult<std::vector<ModelVersion>> SqliteStore::list_model_versions(const std::string& verb,
                                                                        const std::string& kind) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query(
      "SELECT version, trained_on, created_at FROM model_versions WHERE verb_id = ?1 AND kind = ?2 "
      "ORDER BY version");
  q.bind(1, v->id).bind(2, kind);
  std::vector<ModelVersion> out;
  while (q.step()) {
    ModelVersion m{q.int64(0), {}, q.text(2)};
    auto ids = nlohmann::json::parse(q.text(1), nullptr, false);
    if (ids.is_array()) {
      for (const auto& id : ids) m.trained_on.push_back(id.get<std::int64_t>());
    }
    out.push_back(std::move(m));
  }
  if (q.error()) return from_query(q, "listing model versions");
  return out;
}

StoreResult<std::vector<Model>> SqliteStore::list_models(const std::string& kind) {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT v.name, m.version, m.body, m.updated_at FROM models m JOIN verbs v ON v.id = m.verb_id "
      "WHERE m.kind = ?1 ORDER BY v.name");
  q.bind(1, kind);
  std::vector<Model> out;
  while (q.step()) out.push_back({q.text(0), kind, q.int64(1), q.text(2), {}, q.text(3)});
  if (q.error()) return from_query(q, "listing models");
  return out;
}

StoreResult<std::vector<std::pair<std::int64_t, RelationalTrace>>> SqliteStore::training_traces(
    const std::string& verb) {
  VERBD_READER(r);
  auto v = verb_row(*r.get(), verb);
  if (!v) return v.error();
  auto q = r->query(
      "SELECT id, binding, relational FROM demonstrations WHERE verb_id = ?1 AND label = 'success' ORDER BY id");
  q.bind(1, v->id);
  std::vector<std::pair<std::int64_t, RelationalTrace>> out;
  while (q.step()) {
    auto rel = relational_from_json(q.text(2));
    if (!rel) return internal("stored demonstration " + std::to_string(q.int64(0)), rel.error().describe());
    out.emplace_back(q.int64(0), lift(*rel, parse_binding(q.text(1))));
  }
  if (q.error()) return from_query(q, "reading training traces");
  return out;
}

StoreResult<std::optional<IdempotencyRecord>> SqliteStore::find_idempotency(const std::string& key) {
  VERBD_READER(r);
  auto q = r->query("SELECT fingerprint, kind, ids FROM idempotency_keys WHERE key = ?1");
  q.bind(1, key);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading idempotency key");
    return std::optional<IdempotencyRecord>{};
  }
  IdempotencyRecord rec{q.text(0), q.text(1), {}};
  auto j = nlohmann::json::parse(q.text(2), nullptr, false);
  if (j.is_array())
    for (const auto& id : j)
      if (id.is_number_integer()) rec.ids.push_back(id.get<std::int64_t>());
  return std::optional<IdempotencyRecord>(std::move(rec));
}

StoreResult<std::vector<ApiKey>> SqliteStore::list_api_keys() {
  VERBD_READER(r);
  auto q = r->query("SELECT name, sha256, scope FROM api_keys ORDER BY name");
  std::vector<ApiKey> out;
  while (q.step()) out.push_back({q.text(0), q.text(1), q.text(2) == "write"});
  if (q.error()) return from_query(q, "listing api keys");
  return out;
}

StoreResult<StoreStats> SqliteStore::stats() {
  VERBD_READER(r);
  auto q = r->query(
      "SELECT (SELECT count(*) FROM verbs), (SELECT count(*) FROM demonstrations), (SELECT count(*) FROM models)");
  if (!q.step()) return from_query(q, "reading counts");
  StoreStats s;
  s.verbs = q.int64(0);
  s.demonstrations = q.int64(1);
  s.models = q.int64(2);
  auto sc = r->query("SELECT count(*) FROM scenarios");
  if (!sc.step()) return from_query(sc, "reading counts");
  s.scenario_sets = sc.int64(0);
  for (auto st : kJobStatuses) s.executions.emplace_back(st, 0);
  auto ex = r->query("SELECT status, count(*) FROM executions GROUP BY status");
  while (ex.step()) {
    if (auto st = parse_job_status(ex.text(0))) {
      for (auto& [k, n] : s.executions)
        if (k == *st) n = ex.int64(1);
    }
  }
  if (ex.error()) return from_query(ex, "counting executions");
  auto v = r->query("PRAGMA user_version");
  if (v.step()) s.schema_version = static_cast<int>(v.int64(0));
  return s;
}

StoreResult<Done> SqliteStore::ping() {
  VERBD_READER(r);
  auto q = r->query("PRAGMA user_version");
  if (!q.step()) return from_query(q, "ping");
  if (q.int64(0) != kSchemaVersion) {
    return StoreError{StoreCode::kUnavailable, "schema version " + std::to_string(q.int64(0)) + " is not " +
                                                   std::to_string(kSchemaVersion), "db"};
  }
  return Done{};
}

StoreResult<Done> SqliteStore::checkpoint() {
  std::optional<StoreResult<Done>> out;
  on_writer([&] {
    auto q = writer_->query("PRAGMA wal_checkpoint(TRUNCATE)");
    if (!q.step()) out.emplace(from_query(q, "checkpoint"));
    else if (q.int64(0) != 0) out.emplace(StoreError{StoreCode::kUnavailable, "checkpoint blocked by a reader", ""});
    else out.emplace(Done{});
  });
  return std::move(*out);
}

// ---------------------------------------------------------------- scenarios

namespace {

constexpr const char* kScenarioColumns = "id, name, count, created_at";

ScenarioSet scenario_set_from_row(const Query& q) {
  return ScenarioSet{q.int64(0), q.text(1), q.int64(2), q.text(3), std::nullopt};
}

constexpr const char* kExecutionColumns =
    "e.id, v.name, e.scenario_id, e.scenario_index, e.request, e.status, e.attempts, e.result, e.error, "
    "e.model_version, e.created_at, e.started_at, e.finished_at, e.episode, e.demonstration_id";

std::optional<std::string> opt_text(const Query& q, int col) {
  if (q.is_null(col)) return std::nullopt;
  return q.text(col);
}

ExecutionRecord execution_from_row(const Query& q) {
  ExecutionRecord e;
  e.id = q.int64(0);
  e.verb = q.text(1);
  e.scenario_id = q.int64(2);
  e.index = static_cast<std::int32_t>(q.int64(3));
  e.request_json = q.text(4);
  e.status = parse_job_status(q.text(5)).value_or(JobStatus::kFailed);
  e.attempts = static_cast<std::int32_t>(q.int64(6));
  e.result_json = opt_text(q, 7);
  e.error = opt_text(q, 8);
  if (!q.is_null(9)) e.model_version = q.int64(9);
  e.created_at = q.text(10);
  e.started_at = opt_text(q, 11);
  e.finished_at = opt_text(q, 12);
  e.episode = q.int64(13) != 0;
  if (!q.is_null(14)) e.demonstration_id = q.int64(14);
  return e;
}

}  // namespace

StoreResult<ScenarioSet> SqliteStore::create_scenario_set(const std::string& name, const std::string& scenarios_json,
                                                          std::int64_t count, const std::optional<IdempotencyKey>& idem) {
  return write<ScenarioSet>(
      [&](SqliteDb& db) -> StoreResult<ScenarioSet> {
        auto q = db.query("INSERT INTO scenarios(name, scenarios, count, created_at) VALUES (?1, ?2, ?3, ?4)");
        q.bind(1, name).bind(2, scenarios_json).bind(3, count).bind(4, now_rfc3339());
        if (!q.run()) return from_query(q, "storing scenarios");
        const auto id = db.last_insert_rowid();
        if (idem) {
          auto c = claim_idempotency(db, *idem, "scenarios", {id});
          if (!c) return c.error();
        }
        auto r = db.query(std::string("SELECT ") + kScenarioColumns + " FROM scenarios WHERE id = ?1");
        r.bind(1, id);
        if (!r.step()) return from_query(r, "reading scenarios");
        return scenario_set_from_row(r);
      },
      true);
}

StoreResult<ScenarioSetPage> SqliteStore::list_scenario_sets(const Page& page) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kScenarioColumns + " FROM scenarios WHERE id > ?1 ORDER BY id LIMIT ?2");
  q.bind(1, page.after_id).bind(2, std::int64_t{page.size} + 1);
  ScenarioSetPage out;
  while (q.step()) out.items.push_back(scenario_set_from_row(q));
  if (q.error()) return from_query(q, "listing scenarios");
  if (out.items.size() > static_cast<std::size_t>(page.size)) {
    out.items.pop_back();
    out.next_after_id = out.items.back().id;
  }
  return out;
}

StoreResult<ScenarioSet> SqliteStore::get_scenario_set(std::int64_t id, bool with_scenarios) {
  VERBD_READER(r);
  auto q = r->query(std::string("SELECT ") + kScenarioColumns + ", scenarios FROM scenarios WHERE id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading scenarios");
    return StoreError{StoreCode::kNotFound, "no scenario set " + std::to_string(id), "scenario"};
  }
  ScenarioSet s = scenario_set_from_row(q);
  if (with_scenarios) s.scenarios_json = q.text(4);
  return s;
}

// ---------------------------------------------------------------- executions

StoreResult<ExecutionRecord> SqliteStore::execution_row(SqliteDb& db, std::int64_t id) {
  auto q = db.query(std::string("SELECT ") + kExecutionColumns +
                    " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE e.id = ?1");
  q.bind(1, id);
  if (!q.step()) {
    if (q.error()) return from_query(q, "reading execution");
    return StoreError{StoreCode::kNotFound, "no execution " + std::to_string(id), "id"};
  }
  return execution_from_row(q);
}

StoreResult<ExecutionRecord> SqliteStore::create_execution(const NewExecution& job) {
  return write<ExecutionRecord>(
      [&](SqliteDb& db) -> StoreResult<ExecutionRecord> {
        auto v = verb_row(db, job.verb);
        if (!v) return v.error();
        auto s = db.query("SELECT count FROM scenarios WHERE id = ?1");
        s.bind(1, job.scenario_id);
        if (!s.step()) {
          if (s.error()) return from_query(s, "reading scenarios");
          return StoreError{StoreCode::kNotFound, "no scenario set " + std::to_string(job.scenario_id), "scenario"};
        }
        if (job.index < 0 || job.index >= s.int64(0)) {
          return StoreError{StoreCode::kInvalid,
                            "index " + std::to_string(job.index) + " is out of range: scenario set " +
                                std::to_string(job.scenario_id) + " has " + std::to_string(s.int64(0)) +
                                " scenarios",
                            "index"};
        }
        auto q = db.query(
            "INSERT INTO executions(verb_id, scenario_id, scenario_index, request, status, created_at, episode) "
            "VALUES (?1, ?2, ?3, ?4, 'queued', ?5, ?6)");
        q.bind(1, v->id).bind(2, job.scenario_id).bind(3, std::int64_t{job.index}).bind(4, job.request_json);
        q.bind(5, now_rfc3339()).bind(6, std::int64_t{job.episode ? 1 : 0});
        if (!q.run()) return from_query(q, "storing execution");
        const auto id = db.last_insert_rowid();
        if (job.idempotency) {
          auto c = claim_idempotency(db, *job.idempotency, job.episode ? "episode" : "execution", {id});
          if (!c) return c.error();
        }
        return execution_row(db, id);
      },
      true);
}

StoreResult<ExecutionRecord> SqliteStore::get_execution(std::int64_t id) {
  VERBD_READER(r);
  return execution_row(*r.get(), id);
}

StoreResult<ExecutionPage> SqliteStore::list_executions(const ExecutionFilter& f) {
  VERBD_READER(r);
  std::int64_t verb_id = 0;
  if (f.verb) {
    auto v = verb_row(*r.get(), *f.verb);
    if (!v) return v.error();
    verb_id = v->id;
  }
  auto q = r->query(std::string("SELECT ") + kExecutionColumns +
                    " FROM executions e JOIN verbs v ON v.id = e.verb_id WHERE e.id > ?1 AND (?2 = 0 OR e.verb_id = ?2) "
                    "AND (?3 = '' OR e.status = ?3) AND (?5 < 0 OR e.episode = ?5) ORDER BY e.id LIMIT ?4");
  q.bind(1, f.page.after_id).bind(2, verb_id);
  q.bind(3, f.status ? job_status_name(*f.status) : std::string_view(""));  // not a null view: that binds NULL
  q.bind(4, std::int64_t{f.page.size} + 1);
  q.bind(5, std::int64_t{f.episode ? (*f.episode ? 1 : 0) : -1});
  ExecutionPage out;
  while (q.step()) out.items.push_back(execution_from_row(q));
  if (q.error()) return from_query(q, "listing executions");
  if (out.items.size() > static_cast<std::size_t>(f.page.size)) {
    out.items.pop_back();
    out.next_after_id = out.items.back().id;
  }
  return out;
}

StoreResult<ExecutionRecord> SqliteStore::update_execution(std::int64_t id, const ExecutionUpdate& u) {
  return write_execution(id, u, nullptr);
}

StoreResult<ExecutionRecord> SqliteStore::finish_episode(std::int64_t id, const ExecutionUpdate& u,
                                                         const NewDemonstration& robot_trace) {
  return write_execution(id, u, &robot_trace);
}

StoreResult<ExecutionRecord> SqliteStore::write_execution(std::int64_t id, const ExecutionUpdate& u,
                                                          const NewDemonstration* robot_trace) {
  return write<ExecutionRecord>(
      [&](SqliteDb& db) -> StoreResult<ExecutionRecord> {
        const auto now = now_rfc3339();
        if (robot_trace) {
          if (robot_trace->label) {
            return StoreError{StoreCode::kInvalid, "an episode's robot trace waits for its label", "label"};
          }
          auto e = execution_row(db, id);
          if (!e) return e.error();
          if (!e->episode) {
            return StoreError{StoreCode::kInvalid, "execution " + std::to_string(id) + " is not a teaching episode", "id"};
          }
          if (!e->demonstration_id) {  // a re-run after a crash keeps the first one
            auto v = verb_row(db, e->verb);
            if (!v) return v.error();
            std::int64_t demo_id = 0;
            auto ins = insert_demo(db, *v, *robot_trace, &demo_id);
            if (!ins) return ins.error();
            auto link = db.query("UPDATE executions SET demonstration_id = ?2 WHERE id = ?1");
            link.bind(1, id).bind(2, demo_id);
            if (!link.run()) return from_query(link, "linking the episode's demonstration");
          }
        }
        if (u.status == JobStatus::kRunning) {
          auto q = db.query(
              "UPDATE executions SET status = 'running', started_at = ?2, finished_at = NULL, result = NULL, "
              "error = NULL WHERE id = ?1");
          q.bind(1, id).bind(2, now);
          if (!q.run()) return from_query(q, "updating execution");
        } else {
          auto q = db.query(
              "UPDATE executions SET status = ?2, result = ?3, error = ?4, "
              "model_version = coalesce(?5, model_version), "
              "finished_at = CASE WHEN ?2 = 'queued' THEN NULL ELSE ?6 END WHERE id = ?1");
          q.bind(1, id).bind(2, job_status_name(u.status)).bind_opt(3, u.result_json).bind_opt(4, u.error);
          if (u.model_version) q.bind(5, *u.model_version);
          else q.bind_null(5);
          q.bind(6, now);
          if (!q.run()) return from_query(q, "updating execution");
        }
        if (db.changes() == 0) return StoreError{StoreCode::kNotFound, "no execution " + std::to_string(id), "id"};
        return execution_row(db, id);
      },
      robot_trace == nullptr);  // a stored robot trace is a demonstration: readers must see it
}

StoreResult<std::vector<std::int64_t>> SqliteStore::requeue_executions() {
  return write<std::vector<std::int64_t>>(
      [&](SqliteDb& db) -> StoreResult<std::vector<std::int64_t>> {
        auto u = db.query(
            "UPDATE executions SET status = 'queued', attempts = attempts + 1, started_at = NULL, "
            "finished_at = NULL, result = NULL, error = NULL WHERE status IN ('running', 'interrupted')");
        if (!u.run()) return from_query(u, "re-queueing executions");
        auto q = db.query("SELECT id FROM executions WHERE status = 'queued' ORDER BY id");
        std::vector<std::int64_t> ids;
        while (q.step()) ids.push_back(q.int64(0));
        if (q.error()) return from_query(q, "listing queued executions");
        return ids;
      },
      true);
}

}  // namespace verbd::storage
