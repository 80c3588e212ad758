// SharedDaemonTest: a test suite whose tests share one real daemon, started
// once before the first test and stopped (its database folder removed) after
// the last. After every test the daemon must still answer /livez: whatever a
// test sent, the server keeps serving. `Suite` is the derived class, so each
// suite gets its own daemon.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "daemon.h"
#include "http_util.h"

namespace verbd::testing {

template <typename Suite>
class SharedDaemonTest : public ::testing::Test {
 protected:
  // Starts the suite's daemon with `extra` flags; call it first in the
  // suite's SetUpTestSuite, as ASSERT_TRUE(start_daemon("tag")).
  static bool start_daemon(const std::string& tag, std::vector<std::string> extra = {}) {
    dir_ = new std::string(temp_dir(tag));
    daemon_ = new Daemon(*dir_ + "/verbd.db", std::move(extra));
    return daemon_->start();
  }
  static void TearDownTestSuite() {
    delete daemon_;
    daemon_ = nullptr;
    if (dir_) std::filesystem::remove_all(*dir_);
    delete dir_;
    dir_ = nullptr;
  }
  void TearDown() override {
    auto c = daemon_->client();
    EXPECT_EQ(get(*c, "/livez").status, 200) << "the server stopped serving";
  }

  static inline Daemon* daemon_ = nullptr;
  static inline std::string* dir_ = nullptr;
};

}  // namespace verbd::testing
