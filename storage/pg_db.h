// The libpq plumbing of PgStore (storage/pg_store.h): PgParams (the
// parameters of one statement: client text never goes into SQL, only into
// these), PgRows (the rows a statement returned), PgConn (one connection)
// and PgPool (a bounded pool of them, with transactions that retry on a
// serialization failure or deadlock). Errors are mapped onto the Store's
// ErrorCode in one place (pg_error). Internal to storage/.
//
// Threading: a PgConn is used by one thread at a time (the pool hands it to
// one caller); PgPool is thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/qual/result.h"

struct pg_conn;
struct pg_result;

namespace verbd::storage {

// The parameters $1, $2, … of one statement, in order. Text parameters are
// sent as text; bytes (add_bytes) in binary, for BYTEA columns.
class PgParams {
 public:
  PgParams& add(std::int64_t v);
  PgParams& add(std::string_view v);
  PgParams& add(const char* v) { return add(std::string_view(v)); }
  PgParams& add(bool v);
  PgParams& add_bytes(std::string_view bytes);
  PgParams& add_opt(const std::optional<std::string>& v);
  PgParams& add_opt(const std::optional<std::int64_t>& v);
  PgParams& add_null();

  int size() const { return static_cast<int>(values_.size()); }
  // For PQexecParams (valid while this object lives and is not changed).
  std::vector<const char*> values() const;
  const std::vector<int>& lengths() const { return lengths_; }
  const std::vector<int>& formats() const { return formats_; }
  // A text parameter holds a NUL character: libpq would cut it there (text
  // parameters are C strings), so the statement is refused instead.
  bool holds_nul() const { return nul_; }

 private:
  std::vector<std::optional<std::string>> values_;
  std::vector<int> lengths_, formats_;
  bool nul_ = false;
};

// The rows of one statement (text format). Owns its PGresult.
class PgRows {
 public:
  explicit PgRows(pg_result* res);
  PgRows(PgRows&& o) noexcept : res_(o.res_) { o.res_ = nullptr; }
  PgRows& operator=(PgRows&& o) noexcept;
  PgRows(const PgRows&) = delete;
  PgRows& operator=(const PgRows&) = delete;
  ~PgRows();

  int size() const;  // rows
  bool empty() const { return size() == 0; }
  std::int64_t affected() const;  // rows an INSERT/UPDATE/DELETE changed
  bool is_null(int row, int col) const;
  std::string text(int row, int col) const;
  std::optional<std::string> opt_text(int row, int col) const;
  std::int64_t int64(int row, int col) const;
  bool boolean(int row, int col) const;  // a BOOLEAN column ('t'/'f')
  // A BYTEA column, decoded from its hex text form (\x…).
  std::string bytes(int row, int col) const;

 private:
  pg_result* res_;
};

// SQLSTATEs the store handles by name.
inline constexpr std::string_view kPgUniqueViolation = "23505";
inline constexpr std::string_view kPgForeignKeyViolation = "23503";
inline constexpr std::string_view kPgSerializationFailure = "40001";
inline constexpr std::string_view kPgDeadlock = "40P01";
inline constexpr std::string_view kPgDiskFull = "53100";

// One connection. query() returns the rows or the error (pg_error);
// sqlstate() is that of the last failed statement ("" when it succeeded),
// so that a caller can tell a unique violation or a retryable failure.
class PgConn {
 public:
  // Connects to `uri` (a libpq connection URI; connect_timeout 10 s unless
  // it sets one) and sets the session up:
  // synchronous_commit on, UTC, and application_name verbd. kUnavailable
  // when the server cannot be reached or refuses.
  static Result<std::unique_ptr<PgConn>> connect(const std::string& uri);
  PgConn(const PgConn&) = delete;
  PgConn& operator=(const PgConn&) = delete;
  ~PgConn();

  Result<PgRows> query(const std::string& sql, const PgParams& params = {});
  // Runs `sql` once per parameter set, in order, in one round trip per 128
  // (libpq's pipeline mode): the rows of each, or the first error (the
  // later ones did not run).
  Result<std::vector<PgRows>> query_each(const std::string& sql, const std::vector<PgParams>& each);
  // Runs SQL without parameters (several statements allowed).
  Status exec(const std::string& sql);
  const std::string& sqlstate() const { return sqlstate_; }
  // False once the connection broke: the pool drops it instead of reusing it.
  bool healthy() const;
  // Not inside a transaction (an aborted or open one makes it unfit for the pool).
  bool idle() const;
  int socket() const;
  pg_conn* handle() const { return conn_; }
  // The backend's process id (NOTIFY tells who sent a notification).
  int backend_pid() const;

 private:
  explicit PgConn(pg_conn* conn) : conn_(conn) {}
  Error failed(pg_result* res, const std::string& sql);
  pg_conn* conn_;
  std::string sqlstate_;
  bool broken_ = false;  // left in a state libpq cannot use again (a pipeline that did not end)
};

// The Store error of a failed statement: kUnavailable when the connection
// is gone or the server refuses for now (class 08, 57P0x, 53xxx — with
// where = kStorageFull for 53100 — and a serialization failure or deadlock
// that outlived its retries); kInternal for anything else (a bug or a
// damaged database, for the log).
Error pg_error(std::string_view sqlstate, const std::string& what, const std::string& detail);

// Whether a transaction that failed with `sqlstate` may simply be run again.
inline bool pg_retryable(std::string_view sqlstate) {
  return sqlstate == kPgSerializationFailure || sqlstate == kPgDeadlock;
}

// Whether the connection `conn`'s last statement failed on is gone (the
// server closed it: a restart, pg_terminate_backend, a network failure):
// then nothing it began can commit, and the work may be run again on
// another connection.
bool pg_connection_lost(const PgConn& conn);

// A bounded pool of connections to one database.
class PgPool {
 public:
  // Up to `size` connections, opened on demand; a caller waits up to
  // `wait` for one when all are busy, then gets kUnavailable.
  PgPool(std::string uri, int size, std::chrono::milliseconds wait)
      : uri_(std::move(uri)), size_(size), wait_(wait) {}
  PgPool(const PgPool&) = delete;
  PgPool& operator=(const PgPool&) = delete;

  // A connection lent to the caller, returned to the pool when destroyed
  // (dropped instead when it broke or was left inside a transaction).
  class Lease {
   public:
    Lease(PgPool* pool, std::unique_ptr<PgConn> conn) : pool_(pool), conn_(std::move(conn)) {}
    Lease(Lease&& o) noexcept : pool_(o.pool_), conn_(std::move(o.conn_)) { o.pool_ = nullptr; }
    Lease& operator=(Lease&& o) noexcept;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    ~Lease();
    PgConn& operator*() const { return *conn_; }
    PgConn* operator->() const { return conn_.get(); }

   private:
    PgPool* pool_;
    std::unique_ptr<PgConn> conn_;
  };
  Result<Lease> acquire();

  // Runs `body` (PgConn& → R, R a Result<T> or Status) in one transaction
  // (BEGIN `begin` … COMMIT) on a pooled connection. A body that returns an
  // error is rolled back and its error returned; one that fails with a
  // serialization failure or deadlock (pg_retryable: its last statement's
  // SQLSTATE, or the COMMIT's) runs again, up to `attempts` times, so a
  // body must be restartable (keep its effects in what it returns, or reset
  // them at its start). A connection found lost before the COMMIT was sent
  // (pg_connection_lost) is replaced once and the body run again there; one
  // lost during the COMMIT is kUnavailable (whether it committed is unknown). `on_commit` runs after a COMMIT that
  // succeeded, as on_commit(conn, result), with the connection still
  // leased (for post-commit statements).
  template <typename R, typename F, typename C>
  R transaction(const std::string& begin, F&& body, C&& on_commit, int attempts = 8);

  const std::string& uri() const { return uri_; }

 private:
  void give_back(std::unique_ptr<PgConn> conn);

  const std::string uri_;
  const int size_;
  const std::chrono::milliseconds wait_;
  std::mutex mu_;
  std::condition_variable freed_;
  std::vector<std::unique_ptr<PgConn>> idle_;
  int open_ = 0;  // connections that exist (idle or lent)
};

template <typename R, typename F, typename C>
R PgPool::transaction(const std::string& begin, F&& body, C&& on_commit, int attempts) {
  auto lease = acquire();
  if (!lease) return R(lease.error());
  bool replaced = false;
  for (int attempt = 1;; ++attempt) {
    PgConn& c = **lease;
    std::optional<R> out;
    std::optional<std::string> failed_state;
    bool committing = false;
    if (auto b = c.exec(begin); !b) {
      out.emplace(b.error());
    } else {
      try {
        out.emplace(body(c));
      } catch (const std::exception& e) {
        out.emplace(Error{ErrorCode::kInternal, std::string("a database call threw: ") + e.what(), ""});
      } catch (...) {
        out.emplace(Error{ErrorCode::kInternal, "a database call threw an unknown exception", ""});
      }
      if (out->ok()) {
        committing = true;
        auto committed = c.exec("COMMIT");
        if (committed.ok()) {
          on_commit(c, *out);
          return std::move(*out);
        }
        out.emplace(committed.error());
      } else {
        // The body's SQLSTATE (a deadlock, a serialization failure) decides
        // the retry; the ROLLBACK's success would clear it.
        failed_state = c.sqlstate();
        if (c.healthy()) (void)c.exec("ROLLBACK");
      }
    }
    const std::string state = failed_state ? *failed_state : c.sqlstate();
    if (!committing && !replaced && pg_connection_lost(c)) {
      replaced = true;  // nothing of this attempt can have committed: once more on a fresh connection
      lease = acquire();
      if (!lease) return R(lease.error());
      continue;
    }
    if (!pg_retryable(state) || attempt >= attempts || !c.healthy()) return std::move(*out);
    // Another transaction won the race: back off a little, then run again.
    std::this_thread::sleep_for(std::chrono::milliseconds(attempt * 2));
  }
}

}  // namespace verbd::storage
