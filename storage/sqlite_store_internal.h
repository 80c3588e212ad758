// INTERNAL to storage/: the helpers the SqliteStore files (sqlite_store.cpp
// and one .cpp per stored entity) share — the pooled read connection, the
// write-transaction template, error mapping from SQLite and the paging of
// list queries. Not part of the Store contract; include only from
// storage/*.cpp.
#pragma once

#include <sqlite3.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "storage/codecs.h"
#include "storage/relational_codec.h"
#include "storage/sqlite_store.h"
#include "storage/store_internal.h"

namespace verbd::storage {

// The error of a failed SQLite call with result code `rc` (extended or
// primary) and message `detail`: kUnavailable when the database is busy,
// the disk is full (where = kStorageFull) or the file cannot be opened
// (retrying or freeing space may help); kInternal for an I/O error (a
// failing disk needs an operator, not a retry) and anything else.
inline Error from_sqlite(int rc, const std::string& what, const std::string& detail) {
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED: return {ErrorCode::kUnavailable, "the database is busy; retry later", ""};
    case SQLITE_FULL:
      return {ErrorCode::kUnavailable,
              "the disk holding the database is full; writes succeed again once space is freed (" + detail + ")",
              kStorageFull};
    case SQLITE_CANTOPEN: return {ErrorCode::kUnavailable, "the database cannot be opened: " + detail, ""};
    default: return internal(what, detail);
  }
}

// The error of a failed query (see from_sqlite).
inline Error from_query(const Query& q, const std::string& what) {
  return from_sqlite(q.result_code(), what, q.error().value_or("unknown error"));
}

inline std::optional<std::string> opt_text(const Query& q, int col) {
  if (q.is_null(col)) return std::nullopt;
  return q.text(col);
}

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

// Declares `name`, a pooled read connection, returning kUnavailable from
// the enclosing method when none can be opened.
#define VERBD_READER(name) \
  Reader name = reader();  \
  if (!name) return Error{ErrorCode::kUnavailable, "cannot open a read connection", ""}

template <typename R, typename F>
R SqliteStore::write(F&& body, bool job_only) {
  std::optional<R> out;
  WriteEffects fx;
  const Writer::Job job{[&] { out.emplace(write_here<R>(body, fx)); },
                        [&](const Status&) {
                          if (out) finish_write(*out, fx, job_only);
                        }};
  auto ran = writer_.run(job);
  if (!out) return ran.ok() ? R(Error{ErrorCode::kInternal, "the write produced no result", ""}) : R(ran.error());
  return std::move(*out);
}

template <typename R, typename F>
R SqliteStore::write_here(F& body, WriteEffects& fx) {
  std::string error;
  if (txns_batch_ != writer_.batches()) {  // the first write of a new batch
    txns_.clear();
    txns_batch_ = writer_.batches();
    txn_open_ = false;
  }
  if (!txn_open_) {
    // A transaction a failed batch left open (its ROLLBACK failed too)
    // would make every later BEGIN fail and wedge the writer: end it first.
    if (writer_db_->in_transaction()) writer_db_->exec("ROLLBACK", nullptr);
    if (!writer_db_->exec("BEGIN IMMEDIATE", &error)) {
      fx.rc = writer_db_->error_code();
      return from_sqlite(fx.rc, "beginning a write", error);
    }
    txns_.push_back({});
    txn_open_ = true;
  }
  fx.txn = txns_.size() - 1;
  bumped_.clear();
  models_changed_ = false;
  // An exception inside a write (a bug, or memory running out) must not
  // leave its changes in the batch nor the thread dead: it rolls back like
  // any failed write and comes back as a kInternal error.
  R result = Error{ErrorCode::kInternal, "", ""};
  if (!writer_db_->exec("SAVEPOINT w", &error)) {
    result = from_sqlite(writer_db_->error_code(), "beginning a write", error);
  } else {
    try {
      result = body(*writer_db_);
    } catch (const std::exception& e) {
      result = Error{ErrorCode::kInternal, std::string("a write threw: ") + e.what(), ""};
    } catch (...) {
      result = Error{ErrorCode::kInternal, "a write threw an unknown exception", ""};
    }
    if (result.ok() && writer_db_->exec("RELEASE w", &error)) {
      fx.bumped = std::move(bumped_);
      fx.models_changed = models_changed_;
      bumped_.clear();
      return result;
    }
  }
  // Read before ROLLBACK replaces it: what the body's last query or the
  // RELEASE failed with.
  fx.rc = writer_db_->error_code();
  if (result.ok()) result = from_sqlite(fx.rc, "committing a write", error);
  bumped_.clear();  // nothing was bumped after all
  if (writer_db_->in_transaction() && writer_db_->exec("ROLLBACK TO w", nullptr) &&
      writer_db_->exec("RELEASE w", nullptr)) {
    return result;  // only this write failed; the batch goes on
  }
  // SQLite rolled the whole transaction back by itself (after SQLITE_FULL,
  // an I/O error, …) or it cannot be rolled back to the savepoint: every
  // earlier write of the batch in it failed too, and the next write begins
  // a new transaction.
  if (writer_db_->in_transaction()) writer_db_->exec("ROLLBACK", nullptr);
  txns_.back() = {result.error(), fx.rc};
  fx.lost_txn = true;
  txn_open_ = false;
  return result;
}

template <typename R>
void SqliteStore::finish_write(R& result, const WriteEffects& fx, bool job_only) {
  if (fx.txn && txns_[*fx.txn].error && !fx.lost_txn) {
    // Its transaction did not commit: a write that succeeded is lost, and
    // one that failed alone (a duplicate name, an idempotency replay) may
    // have failed because of an earlier write that is now lost too.
    const TxnEnd& end = txns_[*fx.txn];
    result = *end.error;
    note_write(end.rc, &*end.error);
    return;
  }
  if (!result.ok()) {
    note_write(fx.rc, &result.error());
    return;
  }
  if (!job_only) generation_.fetch_add(1, std::memory_order_acq_rel);
  if (fx.models_changed) models_generation_.fetch_add(1, std::memory_order_acq_rel);
  note_write(SQLITE_OK, nullptr);
  if (listener_) {
    for (const auto& [verb_id, change] : fx.bumped) {
      try {
        listener_(verb_id, change);
      } catch (...) {  // the write committed: its caller gets its result
      }
    }
  }
}

}  // namespace verbd::storage
