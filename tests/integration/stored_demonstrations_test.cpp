// Demonstrations stored before the work limits existed (issue #17): one
// over today's limits, written straight into the file as an older server
// or a tool would have, trains none of its verb's models. The daemon checks
// every stored trace with the upload route's own check before it trains on
// it (at start, and wherever stored traces are read for training), leaves
// the one over the limits out, and says so in GET /v1/verbs/{verb}/model
// (`excluded`, with the limit's flag); later trainings of the verb take no
// longer and no more memory than without it.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <filesystem>

#include "integration/daemon.h"
#include "integration/http_util.h"
#include "storage/relational_codec.h"

namespace verbd::testing {
namespace {

using Clock = std::chrono::steady_clock;

// 1 000 fluents over (r2, home) spanning [0, 10^6): 10^9 cells, far past
// --max-trace-cells; as one state per step, training on it would never end.
std::string huge_relational() {
  RelationalTrace t;
  t.length = 1'000'000;
  for (int i = 0; i < 1000; ++i) t.fluents.push_back({"P" + std::to_string(i) + "(r2,home)", 0, 1'000'000});
  return storage::relational_to_blob(t);
}

// Inserts a success demonstration of verb go with `relational` (the stored
// binary form) straight into the file (no server running); its id.
std::int64_t insert_raw(const std::string& db, const std::string& relational) {
  sqlite3* raw = nullptr;
  EXPECT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(raw,
                               "INSERT INTO demonstrations(verb_id, source, label, binding, trace_format, trace, "
                               "relational, steps, fluents, scenario, created_at, updated_at) "
                               "SELECT verb_id, source, 'success', binding, 'fluents', '{}', ?1, 1000000, 1000, NULL, "
                               "created_at, updated_at FROM demonstrations ORDER BY id LIMIT 1",
                               -1, &q, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(raw);
  sqlite3_bind_blob(q, 1, relational.data(), static_cast<int>(relational.size()), SQLITE_TRANSIENT);
  EXPECT_EQ(sqlite3_step(q), SQLITE_DONE) << sqlite3_errmsg(raw);
  sqlite3_finalize(q);
  const std::int64_t id = sqlite3_last_insert_rowid(raw);
  sqlite3_close(raw);
  return id;
}

bool contains_id(const json& ids, std::int64_t id) {
  for (const auto& x : ids) {
    if (x == id) return true;
  }
  return false;
}

TEST(StoredDemonstrations, OneOverTodaysLimitsIsLeftOutOfTrainingAndReported) {
  VERBD_SQLITE_ONLY("it writes the over-limit row straight into the SQLite file");
  const std::string dir = temp_dir("stored-limits");
  const std::string db = dir + "/v.db";
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    auto c = d.client();
    ASSERT_TRUE(teach_go(*c));
    EXPECT_EQ(d.terminate(), 0);
  }
  const std::int64_t huge = insert_raw(db, huge_relational());
  ASSERT_GT(huge, 0);

  Daemon d(db);
  const auto started = Clock::now();
  ASSERT_TRUE(d.start());
  EXPECT_LT(Clock::now() - started, std::chrono::seconds(10));
  auto c = d.client();
  c->set_read_timeout(30, 0);
  const double rss_before = rss_mib(d.pid());

  // Reported once the trainer's build at start has read the verb (off the
  // start-up path), naming the limit's flag; not trained on.
  const json seen = wait_for(*c, "/v1/verbs/go/model", [](const json& j) { return !j["excluded"].empty(); }, 30);
  auto model = get(*c, "/v1/verbs/go/model");
  ASSERT_EQ(model.status, 200) << model.body.dump() << seen.dump();
  ASSERT_EQ(model.body["excluded"].size(), 1u) << model.body.dump();
  EXPECT_EQ(model.body["excluded"][0]["demonstration"], huge);
  EXPECT_NE(model.body["excluded"][0].value("why", std::string()).find("--max-trace-cells"), std::string::npos)
      << model.body.dump();
  EXPECT_FALSE(contains_id(model.body["trained_on"], huge));
  EXPECT_EQ(model.body["trained_on"].size(), 3u);

  // Every later training of the verb, from the rest only, in bounded time.
  const auto sent = Clock::now();
  auto up = post(*c, waiting("/v1/verbs/go/demonstrations"),
                 {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                  {"trace", {{"states", go_states("r2", "home", 4)}}}});
  ASSERT_EQ(up.status, 201) << up.body.dump();
  auto relabel = put(*c, waiting("/v1/demonstrations/" + std::to_string(up.body["id"].get<std::int64_t>()) + "/label"),
                     {{"label", "violation"}});
  EXPECT_EQ(relabel.status, 200) << relabel.body.dump();
  auto vfsm = get(*c, "/v1/verbs/go/model?kind=vfsm");
  ASSERT_EQ(vfsm.status, 200) << vfsm.body.dump();
  EXPECT_FALSE(contains_id(vfsm.body["positive"]["trained_on"], huge)) << vfsm.body.dump();
  EXPECT_EQ(vfsm.body["excluded"].size(), 1u) << vfsm.body.dump();
  auto classify = post(*c, "/v1/classify", {{"trace", {{"states", go_states("r2", "home", 2)}}},
                                            {"binding", {{"agent", "r2"}, {"place", "home"}}}});
  EXPECT_EQ(classify.status, 200) << classify.body.dump();
  EXPECT_LT(Clock::now() - sent, std::chrono::seconds(10));
  EXPECT_LT(rss_mib(d.pid()) - rss_before, 200) << "RSS grew from " << rss_before << " MiB";

  model = get(*c, "/v1/verbs/go/model");
  ASSERT_EQ(model.status, 200);
  EXPECT_FALSE(contains_id(model.body["trained_on"], huge));
  EXPECT_EQ(model.body["excluded"].size(), 1u);

  // Deleted, it is no longer reported.
  EXPECT_EQ(del(*c, waiting("/v1/demonstrations/" + std::to_string(huge))).status, 204);
  model = get(*c, "/v1/verbs/go/model");
  ASSERT_EQ(model.status, 200);
  EXPECT_TRUE(model.body["excluded"].empty()) << model.body.dump();
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
