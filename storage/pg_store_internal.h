// INTERNAL to storage/: the helpers the PgStore files (pg_store.cpp and one
// pg_*.cpp per stored entity) share — the write and read templates and the
// shorthands of a failed query. Not part of the Store contract; include
// only from storage/pg_*.cpp.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "storage/codecs.h"
#include "storage/pg_store.h"
#include "storage/store_internal.h"

namespace verbd::storage {

// Returns the error of `result` (a Result<PgRows>) from the enclosing
// function when it failed.
#define VERBD_PG_TRY(result) \
  if (!(result)) return (result).error()

template <typename R, typename F>
R PgStore::write(F&& body, bool job_only) {
  WriteEffects fx;
  R out = pool_.transaction<R>(
      "BEGIN",
      [&](PgConn& c) -> R {
        fx = WriteEffects{};
        return body(c, fx);
      },
      [&](PgConn& c, R&) {
        if (!job_only) advance_generations(c, fx.models_changed);
      });
  note_write(out.ok() ? nullptr : &out.error());
  // A connection lost during the COMMIT leaves it unknown whether the write
  // committed (kUnavailable): the other processes are told to look again,
  // which costs them a read when it did not.
  if (!out.ok() && out.error().code == ErrorCode::kUnavailable && !job_only) owe_bump(fx.models_changed ? 2 : 1);
  if (out.ok() && !fx.bumped.empty()) tell_listener(fx.bumped);
  return out;
}

template <typename R, typename F>
R PgStore::read(F&& body) {
  // A connection the server closed while it sat in the pool fails the
  // first statement: the read runs once more on a fresh one.
  for (int attempt = 1;; ++attempt) {
    auto lease = pool_.acquire();
    if (!lease) return R(lease.error());
    try {
      R out = body(**lease);
      if (out.ok() || attempt > 1 || !pg_connection_lost(**lease)) return out;
    } catch (const std::exception& e) {
      return R(Error{ErrorCode::kInternal, std::string("a read threw: ") + e.what(), ""});
    } catch (...) {
      return R(Error{ErrorCode::kInternal, "a read threw an unknown exception", ""});
    }
  }
}

template <typename R, typename F>
R PgStore::read_consistent(F&& body) {
  // A read-only snapshot holds no row locks, and its body may decode and
  // lift every demonstration of a verb between statements: the minute's
  // bound on an idle transaction (PgConn::connect) is ten for it. Still
  // bounded: a stopped process's snapshot would hold back vacuum and queue
  // a migration's table lock behind it.
  return pool_.transaction<R>(
      "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY; SET LOCAL idle_in_transaction_session_timeout = '10min'",
      std::forward<F>(body), [](PgConn&, R&) {});
}

}  // namespace verbd::storage
