// Durability: SIGKILL the server in the middle of a burst of uploads; after
// a restart every acknowledged demonstration is there and the signature
// equals a retrain from the stored demonstrations.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "daemon.h"
#include "http_util.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"

namespace verbd::testing {
namespace {

json trace_for(int i) {
  // Varied fluent traces so that the signature alignment has work to do.
  json fl = json::array();
  const int n = 3 + i % 5;
  for (int k = 0; k < n; ++k) {
    fl.push_back({{"p", "P" + std::to_string((i + k) % 7) + "(r" + std::to_string(i % 3) + ",home)"},
                  {"start", k},
                  {"end", k + 1 + (i + k) % 3}});
  }
  return {{"fluents", fl}};
}

TEST(Durability, SigkillDuringABurstLosesNoAcknowledgedUpload) {
  const auto dir = temp_dir("durability");
  const std::string db = dir + "/verbd.db";
  std::set<std::int64_t> acknowledged;
  std::mutex mu;
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    ASSERT_EQ(post(*d.client(), "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
    std::atomic<bool> stop{false};
    std::atomic<int> counter{0};
    std::vector<std::thread> writers;
    for (int t = 0; t < 4; ++t) {
      writers.emplace_back([&] {
        auto c = d.client();
        c->set_read_timeout(5, 0);
        while (!stop.load()) {
          const int i = counter.fetch_add(1);
          const json body{{"label", i % 4 == 3 ? "violation" : "success"},
                          {"binding", {{"agent", "r" + std::to_string(i % 3)}}},
                          {"trace", trace_for(i)}};
          auto a = post(*c, "/v1/verbs/go/demonstrations", body);
          if (a.status == 201) {
            std::lock_guard lock(mu);
            acknowledged.insert(a.body["id"].get<std::int64_t>());
          } else if (a.status == 0) {
            break;  // the server is gone
          }
        }
      });
    }
    // Kill once a good number of uploads were acknowledged (bounded in time).
    for (int i = 0; i < 400; ++i) {
      {
        std::lock_guard lock(mu);
        if (acknowledged.size() >= 60) break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(d.pid(), SIGKILL);
    stop = true;
    for (auto& w : writers) w.join();
    d.kill_hard();
  }
  ASSERT_GE(acknowledged.size(), 10u);

  Daemon d(db);
  ASSERT_TRUE(d.start());
  auto c = d.client();
  // Every acknowledged upload is there.
  for (auto id : acknowledged) EXPECT_EQ(get(*c, "/v1/demonstrations/" + std::to_string(id)).status, 200) << id;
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
  auto model = get(*c, "/v1/verbs/go/model");
  ASSERT_EQ(model.status, 200);
  EXPECT_EQ(model.body["trained_on"].get<std::vector<std::int64_t>>(), success_ids);
  EXPECT_EQ(model.body["model"], expected);
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
