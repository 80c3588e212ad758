// StoreTest: a fresh store per test, opened through storage::open_store,
// and the small demonstrations the storage tests upload. Shared by the
// storage test files; one store per test, used from the test's thread (and
// the threads it starts). The store is a SqliteStore on a file in a
// temporary folder, or, in the PostgreSQL variant of the tests
// (VERBD_TEST_POSTGRES set; tests/support/pg_test_db.h), a PgStore on a
// fresh database. A test about SQLite itself (its file, old SQLite files)
// starts with VERBD_SQLITE_ONLY("why").
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "storage/codecs.h"
#include "storage/open_store.h"
#include "storage/pg_store.h"
#include "storage/relational_codec.h"
#include "storage/sqlite_store.h"
#include "support/pg_test_db.h"

namespace verbd::storage::testing {

// SQL that turns a current file into what schema version 6 wrote: no job
// leases nor stored job events (9), the demonstrations table as its frozen DDL had it, relational forms as JSON
// text (through relational_json(blob), which exec_sql provides). The
// AUTOINCREMENT counter and the indexes are kept.
inline constexpr const char* kDowngradeToV6 = R"sql(
DROP TABLE execution_events;
DROP INDEX executions_by_worker;
ALTER TABLE executions DROP COLUMN worker;
ALTER TABLE executions DROP COLUMN lease_until;
ALTER TABLE executions DROP COLUMN cancel_requested;
CREATE TABLE demonstrations_v6 (
  id            INTEGER PRIMARY KEY AUTOINCREMENT,
  verb_id       INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  source        TEXT NOT NULL CHECK (source IN ('teacher', 'robot')),
  label         TEXT CHECK (label IN ('success', 'violation', 'neither')),
  binding       TEXT NOT NULL,
  trace_format  TEXT NOT NULL,
  trace         TEXT NOT NULL,
  relational    TEXT NOT NULL,
  steps         INTEGER NOT NULL,
  fluents       INTEGER NOT NULL,
  scenario      TEXT,
  created_at    TEXT NOT NULL,
  updated_at    TEXT NOT NULL,
  labelled_change INTEGER NOT NULL DEFAULT 0
) STRICT;
INSERT INTO demonstrations_v6(id, verb_id, source, label, binding, trace_format, trace, relational, steps,
                              fluents, scenario, created_at, updated_at, labelled_change)
  SELECT id, verb_id, source, label, binding, trace_format, trace, relational_json(relational), steps,
         fluents, scenario, created_at, updated_at, labelled_change FROM demonstrations;
UPDATE sqlite_sequence SET seq = (SELECT seq FROM sqlite_sequence WHERE name = 'demonstrations')
  WHERE name = 'demonstrations_v6';
DROP TABLE demonstrations;
ALTER TABLE demonstrations_v6 RENAME TO demonstrations;
CREATE INDEX demonstrations_by_verb ON demonstrations(verb_id, id);
CREATE INDEX demonstrations_by_change ON demonstrations(verb_id, labelled_change);
PRAGMA user_version=6;
)sql";

// SQL that turns a current file holding no models into what schema version 5
// wrote: schema 6's demonstrations (kDowngradeToV6), no change counters, no
// training_removals, model versions with whole training sets, model_training
// following deleted demonstrations. Tests of older versions start from it.
inline const std::string kDowngradeToV5 = std::string(kDowngradeToV6) + R"sql(
DROP INDEX demonstrations_by_change;
ALTER TABLE demonstrations DROP COLUMN labelled_change;
ALTER TABLE verbs DROP COLUMN changes;
ALTER TABLE verbs DROP COLUMN trained_through;
DROP TABLE training_removals;
DROP TABLE model_training;
CREATE TABLE model_training (
  verb_id           INTEGER NOT NULL,
  kind              TEXT NOT NULL,
  demonstration_id  INTEGER NOT NULL REFERENCES demonstrations(id) ON DELETE CASCADE,
  PRIMARY KEY (verb_id, kind, demonstration_id),
  FOREIGN KEY (verb_id, kind) REFERENCES models(verb_id, kind) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;
DROP TABLE model_versions;
CREATE TABLE model_versions (
  verb_id     INTEGER NOT NULL REFERENCES verbs(id) ON DELETE CASCADE,
  kind        TEXT NOT NULL,
  version     INTEGER NOT NULL,
  trained_on  TEXT NOT NULL,
  created_at  TEXT NOT NULL,
  PRIMARY KEY (verb_id, kind, version)
) STRICT, WITHOUT ROWID;
PRAGMA user_version=5;
)sql";

// Runs `sql` on the file at `path` with a plain connection; the error, or
// empty.
inline std::string exec_sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) {
    sqlite3_close(db);
    return "cannot open " + path;
  }
  // relational_json(blob): the JSON text form of a stored relational form,
  // for the downgrades above (NULL when the blob does not decode).
  sqlite3_create_function_v2(
      db, "relational_json", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr,
      [](sqlite3_context* ctx, int, sqlite3_value** argv) {
        const auto* p = static_cast<const char*>(sqlite3_value_blob(argv[0]));
        const auto n = static_cast<std::size_t>(sqlite3_value_bytes(argv[0]));
        auto trace = relational_from_blob(p == nullptr ? std::string_view{} : std::string_view(p, n));
        if (!trace) return sqlite3_result_null(ctx);
        const auto text = relational_to_json(*trace);
        sqlite3_result_text64(ctx, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
      },
      nullptr, nullptr, nullptr);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  std::string message = rc == SQLITE_OK ? "" : (err ? err : "failed");
  sqlite3_free(err);
  sqlite3_close(db);
  return message;
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("verbd-store-" + std::to_string(::getpid()) + "-" + test->test_suite_name() + "." + test->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "s.db").string();
    pg_ = verbd::testing::fresh_pg_database(test->name());
    reopen();
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  // Whether the store is the PostgreSQL one.
  bool on_postgres() const { return pg_.has_value(); }
  // What the store was opened from (open_store's `db`): the file or the URI.
  const std::string& db() const { return pg_ ? *pg_ : path_; }
  // The schema version the store's backend writes.
  int schema_version() const { return on_postgres() ? PgStore::kSchemaVersion : SqliteStore::kSchemaVersion; }
  // The options every test opens its store with unless it says otherwise.
  static StoreOptions options() {
    StoreOptions o;
    o.busy_timeout_ms = 2000;
    return o;
  }
  void reopen(const StoreOptions& options = StoreTest::options()) {
    store_.reset();
    auto s = open_store(db(), options);
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(s).value();
  }
  // A demonstration of verb role "agent" bound to `obj` with `n` fluents.
  static NewDemonstration demo(std::optional<Label> label, int n, const std::string& obj = "r2") {
    NewDemonstration d;
    d.label = label;
    d.binding = {{"agent", obj}};
    d.trace_format = "fluents";
    d.trace_json = "{}";
    for (int k = 0; k < n; ++k) d.relational.fluents.push_back({"P" + std::to_string(k % 4) + "(" + obj + ")", k, k + 2});
    d.relational.length = n + 2;
    return d;
  }
  // Runs `sql` on the closed store's file with a plain connection.
  void exec_on_file(const std::string& sql) { ASSERT_EQ(exec_sql(path_, sql), ""); }
  // Turns the closed store's file (holding no models) into what schema
  // version 5 wrote (kDowngradeToV5).
  void downgrade_to_v5() { exec_on_file(kDowngradeToV5); }
  // … into what schema version 6 wrote (kDowngradeToV6).
  void downgrade_to_v6() { exec_on_file(kDowngradeToV6); }
  // The single integer `sql` reads from the file (through another connection).
  std::int64_t count_on_file(const std::string& sql) {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr);
    sqlite3_step(st);
    const auto n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(db);
    return n;
  }
  // The single integer `sql` (SQL both backends read alike) reads from the
  // store's database through another connection: the file, or the
  // PostgreSQL database; -1 when the query fails.
  std::int64_t count_rows(const std::string& sql) {
    if (!on_postgres()) return count_on_file(sql);
    const auto n = verbd::testing::pg_scalar(*pg_, sql);
    EXPECT_TRUE(n.has_value()) << sql;
    return n.value_or(-1);
  }

  std::filesystem::path dir_;
  std::string path_;
  std::optional<std::string> pg_;  // the PostgreSQL database's URI, in that variant
  std::unique_ptr<Store> store_;
};

}  // namespace verbd::storage::testing
