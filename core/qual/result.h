// Result<T> and Status: a value, or an Error a user can act on. Errors cross
// module boundaries as values; exceptions never do (DESIGN.md §6). This is
// the one error style of verbd: core, storage and the job runner return
// these, and the API maps an Error to an HTTP problem in one place
// (api/problem.h).
//
// An Error carries a code (what kind of failure, which the API turns into a
// status), a human-readable message and, where the error is about a piece
// of input, the path of the offending field ("trace.fluents[3].end") or the
// place in a file ("approach.lisp:12"). Result and Status are plain value
// types: copyable when T is, not thread-safe beyond that.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace verbd {

enum class ErrorCode {
  kInvalid,      // the input is malformed or contradicts stored data (the default)
  kNotFound,     // the named thing does not exist
  kConflict,     // it exists already, or the request clashes with its state
  kReplay,       // an idempotency key was used already: replay its record
  kUnavailable,  // a resource is busy or cannot be reached; retrying may help
  kInternal,     // anything else; the message is for the log, not the client
};

struct Error {
  ErrorCode code = ErrorCode::kInvalid;
  std::string message;  // what went wrong and what was expected
  std::string where;    // field path or file:line; empty when not about input

  Error() = default;
  Error(std::string message_, std::string where_ = {})  // NOLINT: implicit by design
      : message(std::move(message_)), where(std::move(where_)) {}
  Error(ErrorCode code_, std::string message_, std::string where_ = {})
      : code(code_), message(std::move(message_)), where(std::move(where_)) {}

  std::string describe() const { return where.empty() ? message : where + ": " + message; }
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}       // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}   // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }

  const T& value() const& { assert(ok()); return std::get<T>(v_); }
  T& value() & { assert(ok()); return std::get<T>(v_); }
  // By value, so that `for (auto& x : f().value())` does not dangle.
  T value() && { assert(ok()); return std::get<T>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  const Error& error() const { assert(!ok()); return std::get<Error>(v_); }

 private:
  std::variant<T, Error> v_;
};

// Result<void>: success or an error.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  static Status Ok() { return Status(); }
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { assert(!ok_); return error_; }

 private:
  Error error_;
  bool ok_ = true;
};

}  // namespace verbd
