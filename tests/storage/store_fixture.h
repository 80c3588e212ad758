// StoreTest: a fresh SqliteStore in a temporary folder per test, and the
// small demonstrations the storage tests upload. Shared by the storage test
// files; one store per test, used from the test's thread (and the threads
// it starts).
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "storage/sqlite_store.h"

namespace verbd::storage::testing {

// SQL that turns a current file holding no models into what schema version 5
// wrote: no change counters, no training_removals, model versions with whole
// training sets, model_training following deleted demonstrations. Tests of
// older versions start from it.
inline constexpr const char* kDowngradeToV5 = R"sql(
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
    dir_ = std::filesystem::temp_directory_path() /
           ("verbd-store-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "s.db").string();
    reopen({path_, 2000});
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  void reopen(const SqliteOptions& options) {
    store_.reset();
    auto s = SqliteStore::open(options);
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

  std::filesystem::path dir_;
  std::string path_;
  std::unique_ptr<SqliteStore> store_;
};

}  // namespace verbd::storage::testing
