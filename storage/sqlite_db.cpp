#include "storage/sqlite_db.h"

#include <sqlite3.h>

namespace verbd::storage {

Query::~Query() {
  if (stmt_ != nullptr) {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
}

Query& Query::bind(int i, std::int64_t v) {
  if (stmt_ != nullptr) sqlite3_bind_int64(stmt_, i, v);
  return *this;
}

Query& Query::bind(int i, std::string_view v) {
  if (stmt_ != nullptr)
    sqlite3_bind_text64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  return *this;
}

Query& Query::bind_blob(int i, std::string_view bytes) {
  if (stmt_ != nullptr) sqlite3_bind_blob64(stmt_, i, bytes.data(), bytes.size(), SQLITE_TRANSIENT);
  return *this;
}

Query& Query::bind_opt(int i, const std::optional<std::string>& v) {
  return v ? bind(i, std::string_view(*v)) : bind_null(i);
}

Query& Query::bind_null(int i) {
  if (stmt_ != nullptr) sqlite3_bind_null(stmt_, i);
  return *this;
}

bool Query::step() {
  if (stmt_ == nullptr) {
    if (!error_) error_ = "statement could not be prepared: " + db_->errmsg();
    rc_ = SQLITE_ERROR;
    return false;
  }
  rc_ = sqlite3_step(stmt_);
  if (rc_ == SQLITE_ROW) return true;
  if (rc_ != SQLITE_DONE) error_ = db_->errmsg();
  return false;
}

bool Query::run() {
  while (step()) {
  }
  return !error_;
}

std::int64_t Query::int64(int col) const { return sqlite3_column_int64(stmt_, col); }

std::string Query::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  if (p == nullptr) return {};
  return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
}

std::string_view Query::blob(int col) const {
  // The pointer first, then the size (sqlite3_column_blob's documented order).
  const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, col));
  const auto n = static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col));
  return p == nullptr ? std::string_view{} : std::string_view(p, n);
}

bool Query::is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

std::unique_ptr<SqliteDb> SqliteDb::open(const std::string& path, bool create, int busy_timeout_ms,
                                         const std::string& vfs, std::string* error) {
  sqlite3* raw = nullptr;
  const int flags =
      SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX | (create ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, vfs.empty() ? nullptr : vfs.c_str());
  std::unique_ptr<SqliteDb> db(new SqliteDb(raw));
  if (rc != SQLITE_OK) {
    *error = "cannot open " + path + ": " + (raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc));
    return nullptr;
  }
  sqlite3_busy_timeout(raw, busy_timeout_ms);
  sqlite3_extended_result_codes(raw, 1);
  // synchronous=FULL: an acknowledged label or model survives power loss.
  if (!db->exec("PRAGMA foreign_keys=ON; PRAGMA synchronous=FULL;", error)) return nullptr;
  return db;
}

SqliteDb::~SqliteDb() {
  for (auto& [sql, stmt] : stmts_) sqlite3_finalize(stmt);
  sqlite3_close(db_);
}

Query SqliteDb::query(const std::string& sql) {
  auto it = stmts_.find(sql);
  if (it == stmts_.end()) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT,
                           &stmt, nullptr) != SQLITE_OK) {
      return Query(*this, nullptr);
    }
    it = stmts_.emplace(sql, stmt).first;
  }
  return Query(*this, it->second);
}

bool SqliteDb::exec(const std::string& sql, std::string* error) {
  char* msg = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &msg) != SQLITE_OK) {
    if (error != nullptr) *error = msg ? msg : errmsg();
    sqlite3_free(msg);
    return false;
  }
  return true;
}

std::int64_t SqliteDb::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
int SqliteDb::changes() const { return sqlite3_changes(db_); }
std::string SqliteDb::errmsg() const { return sqlite3_errmsg(db_); }
int SqliteDb::error_code() const { return sqlite3_extended_errcode(db_); }
bool SqliteDb::in_transaction() const { return sqlite3_get_autocommit(db_) == 0; }

}  // namespace verbd::storage
