// TwoStores: two Store instances on one database, as two verbd processes
// would open it: a SQLite file opened twice, or (VERBD_TEST_POSTGRES) a
// fresh PostgreSQL database opened twice. A parameterized fixture's
// PostgreSQL variant skips when the variable is unset.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>

#include "storage/open_store.h"
#include "support/pg_test_db.h"

namespace verbd::testing {

class TwoStoresTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string tag = info->test_suite_name();
    tag += std::string("_") + info->name();
    if (GetParam() == "postgres") {
      auto uri = fresh_pg_database(tag);
      if (!uri) GTEST_SKIP() << "VERBD_TEST_POSTGRES is not set";
      db_ = *uri;
    } else {
      for (char& c : tag) {
        if (c == '/') c = '_';
      }
      dir_ = std::filesystem::temp_directory_path() / ("verbd-two-" + std::to_string(::getpid()) + "-" + tag);
      std::filesystem::remove_all(dir_);
      std::filesystem::create_directories(dir_);
      db_ = (dir_ / "s.db").string();
    }
    storage::StoreOptions o;
    o.busy_timeout_ms = 2000;
    o.poll_interval = std::chrono::milliseconds(50);
    for (auto* s : {&a_, &b_}) {
      auto opened = storage::open_store(db_, o);
      ASSERT_TRUE(opened.ok()) << opened.error().message;
      *s = std::move(opened).value();
    }
  }
  void TearDown() override {
    a_.reset();
    b_.reset();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  std::string db_;
  std::filesystem::path dir_;
  std::unique_ptr<storage::Store> a_, b_;  // the two "processes'" stores
};

// "sqlite" / "postgres" as the test name's suffix.
inline std::string backend_name(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

}  // namespace verbd::testing
