// The store backends a backend-neutral store test runs on: SQLite always
// (a fresh file per test, in a folder of this process removed at exit),
// PostgreSQL when a test cluster is given (VERBD_TEST_POSTGRES, a fresh
// database per test, tests/support/pg_test_db.h); otherwise the PostgreSQL
// variant skips, saying why. A cluster that is given but fails throws (the
// test fails, it does not skip).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/open_store.h"
#include "storage/sqlite_store.h"
#include "support/pg_test_db.h"

namespace verbd::storage::testing {

struct Backend {
  std::string name;
  // A fresh, empty store for the test named `tag`; null when this backend
  // cannot run here (skip_reason says why).
  std::function<std::unique_ptr<Store>(const std::string& tag)> open;
  std::string skip_reason;
};

inline std::filesystem::path backend_scratch_dir() {
  // Removed when the test program exits.
  struct Dir {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("verbd-backends-" + std::to_string(::getpid()));
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static Dir dir;
  std::filesystem::create_directories(dir.path);
  return dir.path;
}

// The path of SQLite file `name` in the scratch folder, with no file there
// yet: one an earlier test (or --gtest_repeat run) left is removed, with
// its -wal and -shm.
inline std::string fresh_scratch_db(const std::string& name) {
  const std::string path = (backend_scratch_dir() / name).string();
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix, ec);
  return path;
}

inline std::vector<Backend> store_backends() {
  std::vector<Backend> out;
  out.push_back({"sqlite",
                 [](const std::string& tag) -> std::unique_ptr<Store> {
                   auto s = SqliteStore::open({fresh_scratch_db(tag + ".db"), 2000});
                   if (!s) return nullptr;
                   return std::move(s).value();
                 },
                 "the SQLite store could not be opened"});
  out.push_back({"postgres",
                 [](const std::string& tag) -> std::unique_ptr<Store> {
                   auto uri = verbd::testing::fresh_pg_database(tag);
                   if (!uri) return nullptr;
                   auto s = open_store(*uri, StoreOptions{});
                   if (!s) throw std::runtime_error("opening " + *uri + ": " + s.error().message);
                   return std::move(s).value();
                 },
                 "VERBD_TEST_POSTGRES is not set"});
  return out;
}

}  // namespace verbd::storage::testing
