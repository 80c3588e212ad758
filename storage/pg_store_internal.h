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
  if (out.ok() && !fx.bumped.empty()) tell_listener(fx.bumped);
  return out;
}

template <typename R, typename F>
R PgStore::read(F&& body) {
  auto lease = pool_.acquire();
  if (!lease) return R(lease.error());
  try {
    return body(**lease);
  } catch (const std::exception& e) {
    return R(Error{ErrorCode::kInternal, std::string("a read threw: ") + e.what(), ""});
  } catch (...) {
    return R(Error{ErrorCode::kInternal, "a read threw an unknown exception", ""});
  }
}

template <typename R, typename F>
R PgStore::read_consistent(F&& body) {
  return pool_.transaction<R>("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY", std::forward<F>(body),
                              [](PgConn&, R&) {});
}

}  // namespace verbd::storage
