// The PostgreSQL databases of the tests' PostgreSQL variants (issue #20).
//
// ctest starts a throwaway cluster (tests/support/pg_cluster.sh, the
// `postgres_start` fixture) and runs the PostgreSQL variant of the storage
// and integration tests with VERBD_TEST_POSTGRES set to the libpq URI of its
// `postgres` database, whose user may CREATE DATABASE. Against an existing
// server, set it yourself (e.g. postgresql://me@localhost/postgres).
//
// fresh_pg_database(tag) creates a new, empty database with a name of its
// own per call and returns its URI; nullopt when VERBD_TEST_POSTGRES is
// unset (the test then runs on SQLite, or skips with kPgUnset). Every
// database it made is dropped when the test that made it ends, or, when it
// was made outside a test (a suite's shared daemon), when its test suite
// ends; a failure to create one throws (gtest reports it as the test's
// failure), a failure to drop one is only a warning (the cluster goes away
// with the fixture).
//
// Not thread-safe: call it from the test's own thread.
#pragma once

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace verbd::testing {

inline constexpr const char* kPgUnset = "VERBD_TEST_POSTGRES is not set";

// Skips the PostgreSQL variant of a test that is about SQLite itself (its
// file, its VFS, its WAL, migrations of old SQLite files): in the test body,
// VERBD_SQLITE_ONLY("why"); the reason is the skip's message.
#define VERBD_SQLITE_ONLY(why) \
  if (::verbd::testing::pg_test_cluster()) GTEST_SKIP() << "SQLite-specific: " << (why)

// The URI of the tests' cluster (VERBD_TEST_POSTGRES), or nullopt.
inline std::optional<std::string> pg_test_cluster() {
  const char* uri = std::getenv("VERBD_TEST_POSTGRES");
  if (uri == nullptr || *uri == '\0') return std::nullopt;
  return std::string(uri);
}

// `uri` (postgresql://[userinfo@][host][:port][/db][?params]) naming the
// database `name` instead of its own.
inline std::string pg_uri_with_database(const std::string& uri, const std::string& name) {
  const auto scheme = uri.find("://");
  const auto from = scheme == std::string::npos ? 0 : scheme + 3;
  const auto query = uri.find('?', from);
  const auto authority_end = std::min(uri.find('/', from), query);
  const auto head = uri.substr(0, authority_end == std::string::npos ? uri.size() : authority_end);
  const auto tail = query == std::string::npos ? std::string() : uri.substr(query);
  return head + "/" + name + tail;
}

// Runs `sql` (one statement, outside a transaction) on the database at
// `uri`; the server's error, or empty.
inline std::string pg_exec(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  if (PQstatus(conn) != CONNECTION_OK) {
    std::string message = "cannot connect to " + uri + ": " + PQerrorMessage(conn);
    PQfinish(conn);
    return message;
  }
  PGresult* res = PQexec(conn, sql.c_str());
  const auto status = PQresultStatus(res);
  std::string message =
      status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK ? "" : std::string(PQresultErrorMessage(res));
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK && message.empty()) message = "failed";
  PQclear(res);
  PQfinish(conn);
  return message;
}

// The single value (as text) the query `sql` reads on the database at
// `uri`, or nullopt when it fails or reads no single non-null value.
inline std::optional<std::string> pg_value(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  std::optional<std::string> value;
  if (PQstatus(conn) == CONNECTION_OK) {
    PGresult* res = PQexec(conn, sql.c_str());
    if (PQresultStatus(res) == PGRES_TUPLES_OK && PQntuples(res) == 1 && PQnfields(res) == 1 && !PQgetisnull(res, 0, 0)) {
      value = std::string(PQgetvalue(res, 0, 0));
    }
    PQclear(res);
  }
  PQfinish(conn);
  return value;
}

// The single integer the query `sql` reads on the database at `uri`, or
// nullopt when it fails or reads no integer.
inline std::optional<std::int64_t> pg_scalar(const std::string& uri, const std::string& sql) {
  const auto text = pg_value(uri, sql);
  if (!text) return std::nullopt;
  char* end = nullptr;
  const long long n = std::strtoll(text->c_str(), &end, 10);
  if (end == text->c_str() || *end != '\0') return std::nullopt;
  return n;
}

namespace pg_detail {

// Drops the databases fresh_pg_database made: at the end of the test that
// made them, and the rest at the end of their test suite.
class Reaper final : public ::testing::EmptyTestEventListener {
 public:
  struct Made {
    std::string name;
    bool in_test;  // made inside a test (not in a suite's set-up)
  };
  static Reaper& instance() {
    static Reaper* reaper = [] {
      auto* r = new Reaper;  // owned by gtest's listener list
      ::testing::UnitTest::GetInstance()->listeners().Append(r);
      return r;
    }();
    return *reaper;
  }
  void made(const std::string& name) {
    made_.push_back({name, ::testing::UnitTest::GetInstance()->current_test_info() != nullptr});
  }
  void OnTestEnd(const ::testing::TestInfo&) override { drop(true); }
  void OnTestSuiteEnd(const ::testing::TestSuite&) override { drop(false); }

 private:
  void drop(bool only_in_test) {
    const auto cluster = pg_test_cluster();
    std::vector<Made> kept;
    for (const auto& m : made_) {
      if (only_in_test && !m.in_test) {
        kept.push_back(m);
        continue;
      }
      // FORCE: a daemon killed at the end of the test may not have closed
      // its connections yet.
      const auto error = cluster ? pg_exec(*cluster, "DROP DATABASE IF EXISTS " + m.name + " WITH (FORCE)") : "";
      if (!error.empty()) std::fprintf(stderr, "warning: cannot drop database %s: %s\n", m.name.c_str(), error.c_str());
    }
    made_ = std::move(kept);
  }
  std::vector<Made> made_;
};

}  // namespace pg_detail

// A new, empty database on the tests' cluster, named after `tag` (letters,
// digits and _ kept, lowercased), this process and a counter; its URI. Nullopt
// when VERBD_TEST_POSTGRES is unset. Throws std::runtime_error when the
// database cannot be created.
inline std::optional<std::string> fresh_pg_database(const std::string& tag) {
  const auto cluster = pg_test_cluster();
  if (!cluster) return std::nullopt;
  static int counter = 0;
  std::string clean;
  for (const char c : tag) {
    if (clean.size() >= 36) break;
    clean += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(static_cast<unsigned char>(c))) : '_';
  }
  // At most 63 bytes (NAMEDATALEN - 1): "t_" + 36 + "_" + pid + "_" + counter.
  const auto name = "t_" + clean + "_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
  auto& reaper = pg_detail::Reaper::instance();
  const auto error = pg_exec(*cluster, "CREATE DATABASE " + name);
  if (!error.empty()) throw std::runtime_error("cannot create test database " + name + ": " + error);
  reaper.made(name);
  return pg_uri_with_database(*cluster, name);
}

}  // namespace verbd::testing
