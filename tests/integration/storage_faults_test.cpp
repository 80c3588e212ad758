// The HTTP side of a failing disk: an in-process Api on a store opened on
// the fault VFS (tests/support/fault_vfs.h), spoken to over HTTP. A write
// refused by a full disk is a 503 storage-full problem with Retry-After, a
// failed fsync a 500 problem; reads (GET, classify, recognize) are served
// meanwhile and /readyz says "degraded"; writes succeed again when space
// returns, without a restart; after reopening, every 2xx-acknowledged
// demonstration is there and the file passes PRAGMA integrity_check.
// The Api is served by the daemon's own transport (server::GuardedServer),
// so every request passes the edge checks a client of `verbd serve` meets.
#include <gtest/gtest.h>
#include <httplib.h>

#include <filesystem>
#include <memory>
#include <thread>

#include "api/api.h"
#include "daemon.h"
#include "http_util.h"
#include "server/http_server.h"
#include "storage/sqlite_store.h"
#include "support/fault_vfs.h"
#include "support/integrity.h"

namespace verbd::testing {
namespace {

class StorageFaultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    VERBD_SQLITE_ONLY("faults of the SQLite file's disk (the fault VFS)");
    vfs().reset();
    dir_ = temp_dir("faults");
    path_ = dir_ + "/f.db";
    auto s = storage::SqliteStore::open({path_, 2000, FaultVfs::kName});
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(s).value();
    api_ = std::make_unique<api::Api>(*store_, api::ApiOptions{});
    ASSERT_TRUE(api_->trainer().start().ok());
    api_->install(server_);
    port_ = server_.bind("127.0.0.1", 0);
    ASSERT_GT(port_, 0);
    listener_ = std::thread([this] { server_.listen_after_bind(); });
    for (int i = 0; i < 500 && !server_.is_running(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_TRUE(server_.is_running());
    client_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
    client_->set_read_timeout(30, 0);
    ASSERT_EQ(post(*client_, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status,
              201);
  }
  void TearDown() override {
    vfs().reset();
    stop();
    std::filesystem::remove_all(dir_);
  }
  void stop() {
    if (listener_.joinable()) {
      server_.stop();
      listener_.join();
    }
    client_.reset();
    api_.reset();
    store_.reset();
  }
  static FaultVfs& vfs() { return FaultVfs::instance(); }

  // Uploads a success demonstration of n approach steps; remembers it when
  // acknowledged.
  Answer upload(int n) {
    auto a = post(*client_, waiting("/v1/verbs/go/demonstrations"),
                  {{"label", "success"},
                   {"binding", {{"agent", "r2"}, {"place", "home"}}},
                   {"trace", {{"states", go_states("r2", "home", n)}}}});
    if (a.status == 201) acked_.push_back(a.body["id"].get<std::int64_t>());
    return a;
  }

  // Waits until nothing but the test writes: the trainer has nothing left
  // to build and no sync came for 200 ms. A one-shot fault armed earlier
  // could be taken by a background write (a build, its claim) instead of
  // the request meant to meet it.
  void settle() {
    int seen = -1;
    for (int i = 0; i < 100; ++i) {
      const int now = vfs().syncs();
      if (now == seen && api_->trainer().queue_length() == 0) return;
      seen = now;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    ADD_FAILURE() << "the store never went quiet";
  }

  // What clients read while writes fail; all of it answers 200.
  void expect_reads_served() {
    EXPECT_EQ(get(*client_, "/v1/verbs/go").status, 200);
    auto list = get(*client_, "/v1/verbs/go/demonstrations?page_size=500");
    EXPECT_EQ(list.status, 200);
    EXPECT_EQ(list.body["demonstrations"].size(), acked_.size()) << list.body.dump();
    const json trace = {{"states", go_states("r2", "home", 3)}};
    auto c = post(*client_, "/v1/classify", {{"trace", trace}});
    EXPECT_EQ(c.status, 200) << c.body.dump();
    auto r = post(*client_, "/v1/recognize", {{"trace", trace}, {"verbs", {"go"}}});
    EXPECT_EQ(r.status, 200) << r.body.dump();
  }

  // Closes everything and checks the file on the default VFS.
  void expect_durable() {
    stop();
    EXPECT_EQ(integrity_check(path_), "ok");
    auto s = storage::SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok()) << s.error().message;
    for (auto id : acked_)
      EXPECT_TRUE((*s)->get_demonstration(id, false).ok()) << "acknowledged demonstration " << id;
    auto list = (*s)->list_demonstrations("go", storage::Page{500, 0}, {});
    ASSERT_TRUE(list.ok());
    EXPECT_EQ(list->items.size(), acked_.size());
  }

  std::string dir_, path_;
  std::unique_ptr<storage::SqliteStore> store_;
  std::unique_ptr<api::Api> api_;
  // Four connections at once, idle keep-alives closed after a second.
  static server::EdgeLimits limits() {
    server::EdgeLimits l;
    l.max_connections = 4;
    l.idle_timeout = std::chrono::milliseconds(1000);
    return l;
  }
  server::GuardedServer server_{limits()};
  int port_ = 0;
  std::thread listener_;
  std::unique_ptr<httplib::Client> client_;
  std::vector<std::int64_t> acked_;
};

TEST_F(StorageFaultsTest, AFullDiskIs503WithRetryAfterReadsGoOnAndWritesResumeWhenSpaceReturns) {
  for (int n = 1; n <= 3; ++n) ASSERT_EQ(upload(n).status, 201);
  vfs().set_disk_full(true);
  int refused = 0;
  for (int i = 0; i < 60 && refused < 3; ++i) {
    auto a = upload(100 + i);
    if (a.status == 201) continue;  // it fitted in space the files already had
    ++refused;
    expect_problem(a, 503);
    EXPECT_EQ(a.body.value("type", ""), "urn:verbd:problem:storage-full");
    EXPECT_NE(a.body.value("detail", "").find("full"), std::string::npos) << a.body.dump();
    EXPECT_EQ(a.headers.count("Retry-After"), 1u);
    expect_reads_served();
    auto ready = get(*client_, "/readyz");
    EXPECT_EQ(ready.status, 200);
    EXPECT_EQ(ready.body.value("status", ""), "degraded") << ready.body.dump();
    EXPECT_NE(client_->Get("/metrics")->body.find("\nverbd_store_write_failing 1\n"), std::string::npos);
  }
  ASSERT_EQ(refused, 3);
  vfs().set_disk_full(false);
  auto after = upload(5);
  EXPECT_EQ(after.status, 201) << after.body.dump();
  EXPECT_EQ(get(*client_, "/readyz").body.value("status", ""), "ready");
  EXPECT_NE(client_->Get("/metrics")->body.find("\nverbd_store_write_failing 0\n"), std::string::npos);
  expect_reads_served();
  expect_durable();
}

TEST_F(StorageFaultsTest, AFailedFsyncIs500AndTheNextWriteSucceeds) {
  ASSERT_EQ(upload(2).status, 201);
  settle();
  vfs().fail_nth_sync(1);
  auto failed = upload(3);
  expect_problem(failed, 500);
  EXPECT_EQ(vfs().faults(), 1);
  expect_reads_served();
  const std::string label = "/v1/demonstrations/" + std::to_string(acked_[0]) + "/label";
  EXPECT_EQ(put(*client_, label, {{"label", "neither"}}).status, 200);
  settle();
  vfs().fail_all_syncs(true);
  expect_problem(put(*client_, label, {{"label", "violation"}}), 500);
  expect_problem(
      post(*client_, "/v1/verbs", {{"name", "meet"}, {"roles", {"agent", "other", "place"}}}), 500);
  vfs().fail_all_syncs(false);
  EXPECT_EQ(
      get(*client_, "/v1/demonstrations/" + std::to_string(acked_[0])).body.value("label", ""),
      "neither");
  EXPECT_EQ(upload(4).status, 201);
  EXPECT_EQ(post(*client_, "/v1/verbs", {{"name", "meet"}, {"roles", {"agent", "other", "place"}}})
                .status,
            201);
  expect_durable();
}

}  // namespace
}  // namespace verbd::testing
