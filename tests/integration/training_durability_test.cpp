// Durability of training off the write path (issue #16): SIGKILL the daemon
// during a burst of labelled uploads, and during a build; after a restart
// every acknowledged demonstration is there, the daemon catches up by itself,
// and its models equal a retrain from the stored demonstrations (a second
// daemon on a copy of the file whose models were deleted).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "daemon.h"
#include "http_util.h"
#include "labelled_burst.h"

namespace verbd::testing {
namespace {

constexpr int kCatchUpSeconds = 240;  // generous: two daemons rebuild on a shared 2-core machine

// Waits until GET …/model says nothing is pending; the answer.
json caught_up(httplib::Client& c, const std::string& verb) {
  return wait_for(
      c, "/v1/verbs/" + verb + "/model",
      [](const json& m) { return m.contains("pending") && m["pending"] == false; }, kCatchUpSeconds);
}

// What must equal a retrain: the signature and both Verb FSMs with their training sets.
json models_of(httplib::Client& c, const std::string& verb) {
  auto sig = get(c, "/v1/verbs/" + verb + "/model?kind=signature");
  auto fsm = get(c, "/v1/verbs/" + verb + "/model?kind=vfsm");
  EXPECT_EQ(sig.status, 200) << sig.body.dump();
  EXPECT_EQ(fsm.status, 200) << fsm.body.dump();
  json out{{"signature", sig.body.value("model", json())}, {"signature_trained_on", sig.body.value("trained_on", json())}};
  for (const char* side : {"positive", "negative"}) {
    const json part = fsm.body.value(side, json::object());
    out[side] = {{"machine", part.value("machine", json())}, {"trained_on", part.value("trained_on", json())}};
  }
  return out;
}

bool sql(sqlite3* db, const std::string& text) {
  char* error = nullptr;
  const bool ok = sqlite3_exec(db, text.c_str(), nullptr, nullptr, &error) == SQLITE_OK;
  if (!ok) ADD_FAILURE() << text << ": " << (error != nullptr ? error : "?");
  sqlite3_free(error);
  return ok;
}

// A consistent copy of the daemon's file (it may be running) without any trained model and with every
// verb's training pending, as a fresh start of an old file would be: the daemon started on it retrains
// every verb from its stored demonstrations.
void copy_without_models(const std::string& from, const std::string& to) {
  sqlite3* src = nullptr;
  ASSERT_EQ(sqlite3_open_v2(from.c_str(), &src, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_busy_timeout(src, 10000);
  const bool copied = sql(src, "VACUUM INTO '" + to + "'");
  sqlite3_close(src);
  ASSERT_TRUE(copied);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(to.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
  const bool ok = sql(db,
                      "BEGIN; DELETE FROM model_versions; DELETE FROM model_training; DELETE FROM models;"
                      " DELETE FROM training_removals;"
                      " UPDATE verbs SET trained_through = 0, changes = max(changes, 1); COMMIT;");
  sqlite3_close(db);
  ASSERT_TRUE(ok);
}

// The models of the daemon on `db` (caught up) equal those a second daemon trains from scratch on a copy.
void expect_models_equal_a_retrain(Daemon& d, const std::string& db, const std::string& verb) {
  auto c = d.client();
  caught_up(*c, verb);
  const json trained = models_of(*c, verb);
  const std::string copy = db + ".retrain";
  copy_without_models(db, copy);
  Daemon fresh(copy);
  ASSERT_TRUE(fresh.start());
  auto f = fresh.client();
  caught_up(*f, verb);
  const json retrained = models_of(*f, verb);
  EXPECT_EQ(trained["signature_trained_on"], retrained["signature_trained_on"]);
  EXPECT_EQ(trained["signature"], retrained["signature"]);
  for (const char* side : {"positive", "negative"}) {
    EXPECT_EQ(trained[side]["trained_on"], retrained[side]["trained_on"]) << side;
    EXPECT_EQ(trained[side]["machine"], retrained[side]["machine"]) << side;
  }
  EXPECT_EQ(fresh.terminate(), 0);
}

std::vector<std::int64_t> ids_of(const json& a) {
  std::vector<std::int64_t> ids;
  if (a.contains("demonstrations")) {
    for (const auto& id : a["demonstrations"]) ids.push_back(id.get<std::int64_t>());
  }
  return ids;
}

TEST(TrainingDurability, SigkillDuringABurstOfLabelledUploads) {
  VERBD_SQLITE_ONLY("the retrain it compares with runs on a copy of the SQLite file");
  const auto dir = temp_dir("training-durability");
  const std::string db = dir + "/verbd.db";
  // The moment of the kill: after a seeded-random number of acknowledged uploads.
  std::mt19937 rng(16);
  const std::size_t kill_after = std::uniform_int_distribution<std::size_t>(40, 200)(rng);
  std::map<std::int64_t, std::string> acknowledged;  // id -> label
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    ASSERT_EQ(post(*d.client(), "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
    acknowledged = upload_until_sigkill(d, kill_after, std::chrono::seconds(30));
  }
  ASSERT_GE(acknowledged.size(), kill_after);

  Daemon d(db);
  ASSERT_TRUE(d.start());
  auto c = d.client();
  for (const auto& [id, label] : acknowledged) {
    auto a = get(*c, "/v1/demonstrations/" + std::to_string(id));
    EXPECT_EQ(a.status, 200) << id;
    EXPECT_EQ(a.body.value("label", json()), label) << id;
  }
  // Caught up by itself, and every acknowledged success is in the signature's training set.
  const json model = caught_up(*c, "go");
  std::set<std::int64_t> trained;
  for (const auto& id : model.value("trained_on", json::array())) trained.insert(id.get<std::int64_t>());
  for (const auto& [id, label] : acknowledged) {
    if (label == "success") {
      EXPECT_TRUE(trained.count(id)) << id;
    }
  }
  expect_models_equal_a_retrain(d, db, "go");
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

TEST(TrainingDurability, SigkillDuringABuildResumesItAtStart) {
  VERBD_SQLITE_ONLY("the retrain it compares with runs on a copy of the SQLite file");
  const std::string lisp_path = std::string(VERBD_SHARED_DATA) + "/kerr/ww3d/push.lisp";
  std::ifstream in(lisp_path);
  if (!in) {
    GTEST_SKIP() << "no " << lisp_path;
  }
  std::stringstream text;
  text << in.rdbuf();
  const std::string episodes = text.str();
  // ww3d-sized episodes (~600 steps each): a build over a few hundred of them takes seconds.
  std::string many;
  for (int i = 0; i < 6; ++i) many += episodes;

  const auto dir = temp_dir("training-durability-build");
  const std::string db = dir + "/verbd.db";
  std::set<std::int64_t> acknowledged;
  std::int64_t last = 0;
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    auto c = d.client();
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "push"}, {"roles", {"agent"}}}).status, 201);
    auto neg = post_raw(*c, "/v1/verbs/push:import?label=violation&binding=agent:wubble", episodes, "text/plain");
    ASSERT_EQ(neg.status, 201) << neg.body.dump();
    auto pos = post_raw(*c, "/v1/verbs/push:import?label=success&binding=agent:wubble", many, "text/plain");
    ASSERT_EQ(pos.status, 201) << pos.body.dump();
    for (auto id : ids_of(neg.body)) acknowledged.insert(id);
    for (auto id : ids_of(pos.body)) acknowledged.insert(id);
    const json body{{"label", "success"},
                    {"binding", {{"agent", "wubble"}}},
                    {"trace", {{"states", {{"InFrontOf(wubble,box0)"},
                                           {"InFrontOf(wubble,box0)", "Motion(wubble,)"},
                                           {"Collision(wubble,box0)"}}}}}};
    auto up = post(*c, "/v1/verbs/push/demonstrations", body);
    ASSERT_EQ(up.status, 201) << up.body.dump();
    last = up.body["id"].get<std::int64_t>();
    acknowledged.insert(last);
    // Its training is pending: the build of the imports is still running.
    ASSERT_TRUE(up.body.contains("training")) << up.body.dump();
    EXPECT_EQ(up.body["training"]["pending"], true) << up.body.dump();
    ::kill(d.pid(), SIGKILL);
    d.kill_hard();
  }
  ASSERT_EQ(acknowledged.size(), 25u * 7 + 1);

  Daemon d(db);
  ASSERT_TRUE(d.start());
  auto c = d.client();
  for (auto id : acknowledged) EXPECT_EQ(get(*c, "/v1/demonstrations/" + std::to_string(id)).status, 200) << id;
  const json model = caught_up(*c, "push");
  std::set<std::int64_t> trained;
  for (const auto& id : model.value("trained_on", json::array())) trained.insert(id.get<std::int64_t>());
  EXPECT_TRUE(trained.count(last)) << model.value("trained_on", json()).dump();
  EXPECT_EQ(trained.size(), 25u * 6 + 1);
  expect_models_equal_a_retrain(d, db, "push");
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
