// SqliteDb: one SQLite connection with a cache of prepared statements, and
// Query, a cursor over one prepared statement. Internal to SqliteStore.
//
// Ownership and threading: a SqliteDb owns its connection and statements
// and is used by one thread at a time (it is opened with
// SQLITE_OPEN_NOMUTEX); SqliteStore hands connections to threads. A Query
// borrows a cached statement and resets it when destroyed, so two live
// Queries must not use the same SQL text on one connection.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

struct sqlite3;
struct sqlite3_stmt;

namespace verbd::storage {

class SqliteDb;

class Query {
 public:
  Query(SqliteDb& db, sqlite3_stmt* stmt) : db_(&db), stmt_(stmt) {}
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  ~Query();

  Query& bind(int i, std::int64_t v);
  Query& bind(int i, std::string_view v);
  Query& bind_blob(int i, std::string_view bytes);
  Query& bind_opt(int i, const std::optional<std::string>& v);
  Query& bind_null(int i);

  // Steps once: true when a row is available, false when done. Errors are
  // recorded and returned by error().
  bool step();
  // Steps to the end (for statements without rows); false on error.
  bool run();
  const std::optional<std::string>& error() const { return error_; }
  int result_code() const { return rc_; }

  std::int64_t int64(int col) const;
  std::string text(int col) const;
  // The column's bytes, valid until the next step() or the Query's end.
  std::string_view blob(int col) const;
  bool is_null(int col) const;

 private:
  SqliteDb* db_;
  sqlite3_stmt* stmt_;
  std::optional<std::string> error_;
  int rc_ = 0;
};

class SqliteDb {
 public:
  // Opens (creating when `create`) the database file and applies the
  // per-connection pragmas: busy_timeout, foreign_keys=ON, synchronous=FULL.
  // `vfs` names a registered SQLite VFS; empty: the default one.
  static std::unique_ptr<SqliteDb> open(const std::string& path, bool create, int busy_timeout_ms,
                                        const std::string& vfs, std::string* error);
  SqliteDb(const SqliteDb&) = delete;
  SqliteDb& operator=(const SqliteDb&) = delete;
  ~SqliteDb();

  // A prepared statement for `sql` (prepared once per connection). On a
  // preparation error the Query reports it at the first step.
  Query query(const std::string& sql);
  // Runs SQL text without results (several statements allowed).
  bool exec(const std::string& sql, std::string* error);
  std::int64_t last_insert_rowid() const;
  int changes() const;
  std::string errmsg() const;
  // The extended result code of the last failed call on this connection.
  int error_code() const;
  // True while a transaction is open (BEGIN without COMMIT or ROLLBACK).
  bool in_transaction() const;
  sqlite3* handle() const { return db_; }

 private:
  explicit SqliteDb(sqlite3* db) : db_(db) {}
  sqlite3* db_;
  std::unordered_map<std::string, sqlite3_stmt*> stmts_;
};

}  // namespace verbd::storage
