// Durability: SIGKILL the server in the middle of a burst of uploads; after
// a restart every acknowledged demonstration is there and the signature,
// once the daemon caught up, equals a retrain from the stored demonstrations.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "daemon.h"
#include "http_util.h"
#include "labelled_burst.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"

namespace verbd::testing {
namespace {

TEST(Durability, SigkillDuringABurstLosesNoAcknowledgedUpload) {
  const auto dir = temp_dir("durability");
  const std::string db = dir + "/verbd.db";
  std::map<std::int64_t, std::string> acknowledged;
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    ASSERT_EQ(post(*d.client(), "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
    acknowledged = upload_until_sigkill(d, 60, std::chrono::seconds(4));
  }
  ASSERT_GE(acknowledged.size(), 10u);

  Daemon d(db);
  ASSERT_TRUE(d.start());
  auto c = d.client();
  // Every acknowledged upload is there.
  for (const auto& [id, label] : acknowledged) {
    EXPECT_EQ(get(*c, "/v1/demonstrations/" + std::to_string(id)).status, 200) << id;
  }
  // The model equals a retrain from everything stored (acknowledged or not).
  std::vector<std::int64_t> success_ids;
  std::vector<RelationalTrace> lifted;
  std::string token;
  do {
    auto page = get(*c, "/v1/verbs/go/demonstrations?page_size=500" + (token.empty() ? "" : "&page_token=" + token));
    ASSERT_EQ(page.status, 200);
    for (const auto& item : page.body["demonstrations"]) {
      if (item["label"] != "success") continue;
      auto full = get(*c, "/v1/demonstrations/" + std::to_string(item["id"].get<std::int64_t>()));
      RelationalTrace t;
      for (const auto& f : full.body["trace"]["fluents"]) {
        t.fluents.push_back({f["p"], f["start"], f["end"]});
        t.length = std::max(t.length, f["end"].get<std::int32_t>());
      }
      RoleBinding b;
      for (auto& [role, obj] : full.body["binding"].items()) b.emplace_back(role, obj.get<std::string>());
      lifted.push_back(verbd::lift(t, b));
      success_ids.push_back(item["id"]);
    }
    token = page.body["next_page_token"].is_null() ? "" : page.body["next_page_token"].get<std::string>();
  } while (!token.empty());
  SymbolTable symbols;
  const json expected = train_signature(lifted, symbols).to_json(symbols);
  // Training is off the write path: the restarted daemon resumes what the kill left pending.
  const json model = wait_for(*c, "/v1/verbs/go/model", [](const json& m) { return m.value("pending", true) == false; });
  EXPECT_EQ(model["trained_on"].get<std::vector<std::int64_t>>(), success_ids);
  EXPECT_EQ(model["model"], expected);
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
