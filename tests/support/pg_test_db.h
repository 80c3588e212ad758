// fresh_pg_database: a new, empty PostgreSQL database for one test, on the
// throwaway cluster the environment variable VERBD_TEST_POSTGRES names (a
// libpq URI of the cluster's `postgres` database whose user may CREATE
// DATABASE, e.g. postgresql://verbd@127.0.0.1:55401/postgres). A test's
// PostgreSQL variant skips when it is unset:
//   auto uri = fresh_pg_database("store");
//   if (!uri) GTEST_SKIP() << "VERBD_TEST_POSTGRES is not set";
// Databases are left behind (the cluster is thrown away whole).
#pragma once

#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstdlib>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

namespace verbd::testing {

// The URI of a new database named after `tag` (letters, digits and _ kept,
// the rest dropped; then the process id and a counter), or nullopt when
// VERBD_TEST_POSTGRES is unset. Throws std::runtime_error when the cluster
// cannot be reached or refuses CREATE DATABASE (a broken set-up must fail
// the test, not skip it).
inline std::optional<std::string> fresh_pg_database(const std::string& tag) {
  const char* cluster = std::getenv("VERBD_TEST_POSTGRES");
  if (cluster == nullptr || *cluster == '\0') return std::nullopt;
  static std::atomic<int> counter{0};
  std::string name = "t_";
  for (char c : tag) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      name += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
  }
  name = name.substr(0, 40) + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
         std::to_string(std::random_device{}() % 100000);
  PGconn* conn = PQconnectdb(cluster);
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string why = PQerrorMessage(conn);
    PQfinish(conn);
    throw std::runtime_error("VERBD_TEST_POSTGRES=" + std::string(cluster) + ": " + why);
  }
  PGresult* res = PQexec(conn, ("CREATE DATABASE " + name).c_str());  // `name` is [a-z0-9_] only
  const bool ok = PQresultStatus(res) == PGRES_COMMAND_OK;
  const std::string why = ok ? "" : PQresultErrorMessage(res);
  PQclear(res);
  PQfinish(conn);
  if (!ok) throw std::runtime_error("CREATE DATABASE " + name + ": " + why);
  // The cluster's URI with its database replaced: the path after the host.
  std::string uri = cluster;
  const auto host = uri.find("://");
  const auto slash = uri.find('/', host == std::string::npos ? 0 : host + 3);
  const auto query = uri.find('?');
  if (slash == std::string::npos || (query != std::string::npos && slash > query)) {
    const auto at = query == std::string::npos ? uri.size() : query;
    uri.insert(at, "/" + name);
  } else {
    uri.replace(slash + 1, (query == std::string::npos ? uri.size() : query) - slash - 1, name);
  }
  return uri;
}

}  // namespace verbd::testing
