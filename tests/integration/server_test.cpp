// The running daemon, over HTTP only: verbs, demonstrations in every trace
// format and by import, classification, relabel/delete retraining,
// pagination, idempotency, request ids, metrics, restart.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "shared_daemon.h"
#include "core/learn/training.h"
#include "core/qual/relational_trace.h"

namespace verbd::testing {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string ww3d(const std::string& cls) { return std::string(VERBD_SHARED_DATA) + "/kerr/ww3d/" + cls + ".lisp"; }

// A go-like trace of `n` approach steps by `agent` to `place`.
json go_trace(const std::string& agent, const std::string& place, int n) { return {{"states", go_states(agent, place, n)}}; }
json avoid_states(const std::string& agent, const std::string& place, int n) {
  json states = json::array();
  for (int i = 0; i < n; ++i) states.push_back(json::array({"DistanceIncreased(" + agent + "," + place + ")"}));
  states.push_back(json::array({"Behind(" + agent + "," + place + ")", "DistanceIncreased(" + agent + "," + place + ")"}));
  states.push_back(json::array({"Behind(" + agent + "," + place + ")"}));
  return {{"states", states}};
}

// The signature the server should hold: trained on the success
// demonstrations in id order, each lifted by its binding.
json expected_signature(httplib::Client& c, const std::vector<std::int64_t>& ids) {
  std::vector<RelationalTrace> lifted;
  for (auto id : ids) {
    auto d = get(c, "/v1/demonstrations/" + std::to_string(id));
    EXPECT_EQ(d.status, 200);
    RelationalTrace t;
    RoleBinding b;
    for (auto& [role, obj] : d.body["binding"].items()) b.emplace_back(role, obj.get<std::string>());
    std::sort(b.begin(), b.end());
    // Re-decode via the server's own view: fluents come back as uploaded.
    const auto& tr = d.body["trace"];
    if (tr.contains("fluents")) {
      for (const auto& f : tr["fluents"]) t.fluents.push_back({f["p"], f["start"], f["end"]});
      t.length = tr.value("length", 0);
      if (t.length == 0) for (const auto& f : t.fluents) t.length = std::max(t.length, f.end);
    } else {
      ADD_FAILURE() << "expected_signature handles fluent traces only";
    }
    lifted.push_back(verbd::lift(t, b));
  }
  SymbolTable symbols;
  return train_signature(lifted, symbols).to_json(symbols);
}

class ServerTest : public SharedDaemonTest<ServerTest> {
 protected:
  static void SetUpTestSuite() { ASSERT_TRUE(start_daemon("server")); }
};

TEST_F(ServerTest, VerbsCreateListGetDelete) {
  auto c = daemon_->client();
  auto a = post(*c, "/v1/verbs", {{"name", "crud"}, {"roles", {"agent", "place"}}});
  ASSERT_EQ(a.status, 201) << a.body.dump();
  EXPECT_EQ(a.body["roles"], json({"agent", "place"}));
  EXPECT_EQ(a.headers.find("Location")->second, "/v1/verbs/crud");
  expect_problem(post(*c, "/v1/verbs", {{"name", "crud"}, {"roles", json::array()}}), 409, "name");
  auto list = get(*c, "/v1/verbs");
  ASSERT_EQ(list.status, 200);
  bool found = false;
  for (const auto& v : list.body["verbs"]) found |= v["name"] == "crud";
  EXPECT_TRUE(found);
  EXPECT_EQ(get(*c, "/v1/verbs/crud").body["name"], "crud");
  EXPECT_EQ(del(*c, "/v1/verbs/crud").status, 204);
  expect_problem(get(*c, "/v1/verbs/crud"), 404);
  expect_problem(del(*c, "/v1/verbs/crud"), 404);
}

TEST_F(ServerTest, UploadsInEveryFormatTrainTheSignature) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  const json binding{{"agent", "r2"}, {"place", "home"}};
  auto s = post(*c, waiting("/v1/verbs/go/demonstrations"),
                {{"source", "teacher"}, {"label", "success"}, {"binding", binding}, {"trace", go_trace("r2", "home", 3)}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  EXPECT_EQ(s.body["trace_format"], "states");
  EXPECT_EQ(s.body["steps"], 3);  // collapsed: 5 states, 3 distinct runs
  auto m1 = get(*c, "/v1/verbs/go/model?kind=signature");
  ASSERT_EQ(m1.status, 200) << m1.body.dump();
  EXPECT_EQ(m1.body["version"], 1);
  EXPECT_EQ(m1.body["trained_on"], json::array({s.body["id"]}));

  // Fluents, with another robot's name: lifted to the same roles.
  json fluents{{"fluents", {{{"p", "InFrontOf(bb8,dock)"}, {"start", 0}, {"end", 2}},
                            {{"p", "DistanceDecreased(bb8,dock)"}, {"start", 1}, {"end", 2}},
                            {{"p", "Collision(bb8,dock)"}, {"start", 2}, {"end", 3}}}},
               {"length", 3}};
  auto f = post(*c, waiting("/v1/verbs/go/demonstrations"),
                {{"label", "success"}, {"binding", {{"agent", "bb8"}, {"place", "dock"}}}, {"trace", fluents}});
  ASSERT_EQ(f.status, 201) << f.body.dump();
  EXPECT_EQ(f.body["trace_format"], "fluents");

  // NDJSON: a header line, then one state per line; unlabelled.
  std::string nd = json{{"source", "robot"}, {"binding", binding}, {"format", "states"}}.dump() + "\n";
  const json five = go_trace("r2", "home", 5);
  for (const auto& st : five["states"]) nd += st.dump() + "\n";
  auto n = post_raw(*c, waiting("/v1/verbs/go/demonstrations"), nd, "application/x-ndjson");
  ASSERT_EQ(n.status, 201) << n.body.dump();
  EXPECT_EQ(n.body["source"], "robot");
  EXPECT_TRUE(n.body["label"].is_null());

  auto m2 = get(*c, "/v1/verbs/go/model");
  EXPECT_EQ(m2.body["version"], 2);  // the unlabelled upload did not train
  EXPECT_EQ(m2.body["trained_on"], json({s.body["id"], f.body["id"]}));
  EXPECT_EQ(m2.body["model"]["count"], 2);
  // The history: version 1 on the first success, 2 with both.
  auto hist = get(*c, "/v1/verbs/go/model/versions");
  EXPECT_EQ(hist.status, 200);
  ASSERT_EQ(hist.body["versions"].size(), 2u);
  EXPECT_EQ(hist.body["versions"][0]["version"], 1);
  EXPECT_EQ(hist.body["versions"][0]["added"], json::array({s.body["id"]}));
  EXPECT_EQ(hist.body["versions"][1]["added"], json::array({f.body["id"]}));
  EXPECT_EQ(hist.body["versions"][1]["removed"], json::array());
  EXPECT_EQ(hist.body["versions"][1]["count"], 2);
  EXPECT_EQ(get(*c, "/v1/verbs/nope/model/versions").status, 404);
  EXPECT_EQ(get(*c, "/v1/verbs/go/model/versions?kind=vfsm").status, 422);
  // The lifted model names roles, not objects.
  const std::string dumped = m2.body["model"].dump();
  EXPECT_NE(dumped.find("(agent,place)"), std::string::npos);
  EXPECT_EQ(dumped.find("r2"), std::string::npos);

  auto one = get(*c, "/v1/demonstrations/" + std::to_string(n.body["id"].get<int>()));
  ASSERT_EQ(one.status, 200);
  EXPECT_EQ(one.body["trace"]["states"].size(), 7u);  // the trace as uploaded
}

TEST_F(ServerTest, ImportRelabelDeleteRetrain) {
  if (!std::filesystem::exists(ww3d("approach"))) GTEST_SKIP() << "no ww3d data at " << VERBD_SHARED_DATA;
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "approach"}, {"roles", {"agent"}}}).status, 201);
  auto imp = post_raw(*c, waiting("/v1/verbs/approach:import?binding=agent:wubble"), read_text(ww3d("approach")), "text/plain");
  ASSERT_EQ(imp.status, 201) << imp.body.dump();
  auto ids = imp.body["demonstrations"].get<std::vector<std::int64_t>>();
  ASSERT_GE(ids.size(), 5u);
  auto m = get(*c, "/v1/verbs/approach/model");
  ASSERT_EQ(m.status, 200);
  EXPECT_EQ(m.body["trained_on"].get<std::vector<std::int64_t>>(), ids);
  EXPECT_EQ(m.body["model"], expected_signature(*c, ids));

  // Relabel the first as a violation: retrained without it.
  auto r = put(*c, waiting("/v1/demonstrations/" + std::to_string(ids[0]) + "/label"), {{"label", "violation"}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["label"], "violation");
  std::vector<std::int64_t> rest(ids.begin() + 1, ids.end());
  auto m2 = get(*c, "/v1/verbs/approach/model");
  EXPECT_GT(m2.body["version"].get<int>(), m.body["version"].get<int>());
  EXPECT_EQ(m2.body["trained_on"].get<std::vector<std::int64_t>>(), rest);
  EXPECT_EQ(m2.body["model"], expected_signature(*c, rest));

  // Delete the second: retrained again.
  EXPECT_EQ(del(*c, waiting("/v1/demonstrations/" + std::to_string(ids[1]))).status, 204);
  expect_problem(get(*c, "/v1/demonstrations/" + std::to_string(ids[1])), 404);
  std::vector<std::int64_t> rest2(ids.begin() + 2, ids.end());
  auto m3 = get(*c, "/v1/verbs/approach/model");
  EXPECT_EQ(m3.body["trained_on"].get<std::vector<std::int64_t>>(), rest2);
  EXPECT_EQ(m3.body["model"], expected_signature(*c, rest2));

  // Relabel back to success: included again.
  ASSERT_EQ(put(*c, waiting("/v1/demonstrations/" + std::to_string(ids[0]) + "/label"), {{"label", "success"}}).status, 200);
  auto m4 = get(*c, "/v1/verbs/approach/model");
  std::vector<std::int64_t> back = rest2;
  back.insert(back.begin(), ids[0]);
  EXPECT_EQ(m4.body["trained_on"].get<std::vector<std::int64_t>>(), back);
  EXPECT_EQ(m4.body["model"], expected_signature(*c, back));
  EXPECT_EQ(del(*c, "/v1/verbs/approach").status, 204);
}

TEST_F(ServerTest, ClassifyWw3dEpisodes) {
  if (!std::filesystem::exists(ww3d("approach"))) GTEST_SKIP() << "no ww3d data at " << VERBD_SHARED_DATA;
  auto c = daemon_->client();
  for (const std::string cls : {"jump-over", "left", "right"}) {
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "c-" + cls}, {"roles", {"agent"}}}).status, 201);
    ASSERT_EQ(post_raw(*c, waiting("/v1/verbs/c-" + cls + ":import"), read_text(ww3d(cls)), "text/plain").status, 201);
  }
  // Classify the first episode of each class (a training episode: it must rank its own class first).
  for (const std::string cls : {"jump-over", "left", "right"}) {
    auto list = get(*c, "/v1/verbs/c-" + cls + "/demonstrations?page_size=1");
    auto d = get(*c, "/v1/demonstrations/" + std::to_string(list.body["demonstrations"][0]["id"].get<int>()));
    for (const std::string method : {"signature", "knn"}) {
      auto r = post(*c, "/v1/classify", {{"trace", d.body["trace"]}, {"method", method},
                                         {"verbs", {"c-jump-over", "c-left", "c-right"}}});
      ASSERT_EQ(r.status, 200) << r.body.dump();
      ASSERT_EQ(r.body["ranking"].size(), 3u);
      EXPECT_EQ(r.body["ranking"][0]["verb"], "c-" + cls) << method << " " << r.body.dump();
      EXPECT_LE(r.body["ranking"][0]["distance"].get<double>(), r.body["ranking"][1]["distance"].get<double>());
    }
  }
  expect_problem(post(*c, "/v1/classify", {{"trace", go_trace("a", "b", 2)}, {"verbs", {"c-left", "nope"}}}), 404, "verbs[1]");
  expect_problem(post(*c, "/v1/classify", {{"trace", go_trace("a", "b", 2)}, {"method", "magic"}}), 422, "method");
}

TEST_F(ServerTest, ClassifyLiftsOnlyWithABinding) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "l-go"}, {"roles", {"agent", "place"}}}).status, 201);
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "l-avoid"}, {"roles", {"agent", "place"}}}).status, 201);
  const json b{{"agent", "r2"}, {"place", "home"}};
  for (int n : {2, 3, 4}) {
    ASSERT_EQ(post(*c, waiting("/v1/verbs/l-go/demonstrations"), {{"label", "success"}, {"binding", b}, {"trace", go_trace("r2", "home", n)}}).status, 201);
    ASSERT_EQ(post(*c, waiting("/v1/verbs/l-avoid/demonstrations"), {{"label", "success"}, {"binding", b}, {"trace", avoid_states("r2", "home", n)}}).status, 201);
  }
  const json q = go_trace("wall-e", "box", 3);
  auto lifted = post(*c, "/v1/classify", {{"trace", q}, {"binding", {{"agent", "wall-e"}, {"place", "box"}}},
                                          {"verbs", {"l-go", "l-avoid"}}});
  ASSERT_EQ(lifted.status, 200) << lifted.body.dump();
  EXPECT_EQ(lifted.body["ranking"][0]["verb"], "l-go");
  EXPECT_LT(lifted.body["ranking"][0]["distance"].get<double>(), 0.5);
  // Without the binding the objects' names match no role: nothing matches.
  auto raw = post(*c, "/v1/classify", {{"trace", q}, {"verbs", {"l-go", "l-avoid"}}});
  ASSERT_EQ(raw.status, 200);
  EXPECT_EQ(raw.body["ranking"][0]["distance"].get<double>(), 1.0);
}

TEST_F(ServerTest, Pagination) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "pages"}, {"roles", {"agent", "place"}}}).status, 201);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 7; ++i) {
    auto d = post(*c, waiting("/v1/verbs/pages/demonstrations"), {{"trace", go_trace("a", "b", i + 1)}});
    ASSERT_EQ(d.status, 201);
    ids.push_back(d.body["id"]);
  }
  std::vector<std::int64_t> seen;
  std::string token;
  int pages = 0;
  do {
    auto p = get(*c, "/v1/verbs/pages/demonstrations?page_size=3" + (token.empty() ? "" : "&page_token=" + token));
    ASSERT_EQ(p.status, 200) << p.body.dump();
    for (const auto& d : p.body["demonstrations"]) {
      seen.push_back(d["id"]);
      EXPECT_FALSE(d.contains("trace"));
    }
    token = p.body["next_page_token"].is_null() ? "" : p.body["next_page_token"].get<std::string>();
    ++pages;
  } while (!token.empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(seen, ids);
  expect_problem(get(*c, "/v1/verbs/pages/demonstrations?page_size=0"), 422, "page_size");
  expect_problem(get(*c, "/v1/verbs/pages/demonstrations?page_token=garbage"), 422, "page_token");
  expect_problem(get(*c, "/v1/verbs/nope/demonstrations"), 404);
}

// The verb view counts demonstrations by label and says what is trained;
// the list of demonstrations filters by label and by source, across pages.
TEST_F(ServerTest, VerbViewCountsLabelsAndDemonstrationsFilter) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "counted"}, {"roles", {"agent", "place"}}}).status, 201);
  auto fresh = get(*c, "/v1/verbs/counted");
  EXPECT_EQ(fresh.body["labels"], json({{"success", 0}, {"violation", 0}, {"neither", 0}, {"unlabelled", 0}}));
  EXPECT_EQ(fresh.body["training"], json({{"changes", 0}, {"trained_through", 0}, {"pending", false}}));
  EXPECT_EQ(fresh.body["models"], json::object());
  // success ×3 (one from the robot), violation, neither, unlabelled ×2.
  const std::vector<std::pair<json, std::string>> demos = {
      {"success", "teacher"}, {"violation", "teacher"}, {"success", "robot"}, {nullptr, "teacher"},
      {"neither", "robot"},   {"success", "teacher"},   {nullptr, "robot"}};
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < demos.size(); ++i) {
    json body{{"source", demos[i].second}, {"binding", {{"agent", "a"}, {"place", "b"}}},
              {"trace", go_trace("a", "b", static_cast<int>(i) + 1)}};
    if (!demos[i].first.is_null()) body["label"] = demos[i].first;
    auto d = post(*c, waiting("/v1/verbs/counted/demonstrations"), body);
    ASSERT_EQ(d.status, 201) << d.body.dump();
    ids.push_back(d.body["id"]);
  }
  auto v = get(*c, "/v1/verbs/counted");
  EXPECT_EQ(v.body["demonstrations"], 7);
  EXPECT_EQ(v.body["labels"], json({{"success", 3}, {"violation", 1}, {"neither", 1}, {"unlabelled", 2}}));
  EXPECT_EQ(v.body["training"]["pending"], false);  // every upload waited for its build
  EXPECT_EQ(v.body["training"]["trained_through"], v.body["training"]["changes"]);
  EXPECT_GE(v.body["models"].value("signature", 0), 1);
  EXPECT_GE(v.body["models"].value("vfsm-positive", 0), 1);
  bool listed = false;
  std::string after;
  for (int pages = 0; pages < 100 && !listed; ++pages) {
    auto list = get(*c, "/v1/verbs?page_size=500" + (after.empty() ? "" : "&page_token=" + after));
    ASSERT_EQ(list.status, 200);
    for (const auto& item : list.body["verbs"]) {
      if (item["name"] == "counted") {
        listed = true;
        EXPECT_EQ(item["labels"], v.body["labels"]);
        EXPECT_EQ(item["models"], v.body["models"]);
      }
    }
    if (list.body["next_page_token"].is_null()) break;
    after = list.body["next_page_token"].get<std::string>();
  }
  EXPECT_TRUE(listed);
  // Every page of a filtered list, two at a time.
  auto ids_of = [&](const std::string& query) {
    std::vector<std::int64_t> seen;
    std::string token;
    for (int pages = 0; pages < 10; ++pages) {
      auto p = get(*c, "/v1/verbs/counted/demonstrations?page_size=2&" + query + (token.empty() ? "" : "&page_token=" + token));
      EXPECT_EQ(p.status, 200) << p.body.dump();
      for (const auto& d : p.body["demonstrations"]) seen.push_back(d["id"]);
      if (p.body["next_page_token"].is_null()) break;
      token = p.body["next_page_token"].get<std::string>();
    }
    return seen;
  };
  EXPECT_EQ(ids_of("label=success"), (std::vector<std::int64_t>{ids[0], ids[2], ids[5]}));
  EXPECT_EQ(ids_of("label=unlabelled"), (std::vector<std::int64_t>{ids[3], ids[6]}));
  EXPECT_EQ(ids_of("source=robot"), (std::vector<std::int64_t>{ids[2], ids[4], ids[6]}));
  EXPECT_EQ(ids_of("label=success&source=teacher"), (std::vector<std::int64_t>{ids[0], ids[5]}));
  EXPECT_EQ(ids_of("label=violation&source=robot"), std::vector<std::int64_t>{});
  expect_problem(get(*c, "/v1/verbs/counted/demonstrations?label=good"), 422, "label");
  expect_problem(get(*c, "/v1/verbs/counted/demonstrations?source=alien"), 422, "source");
  // A relabel and a delete move the counts.
  ASSERT_EQ(put(*c, waiting("/v1/demonstrations/" + std::to_string(ids[3]) + "/label"), {{"label", "violation"}}).status, 200);
  ASSERT_EQ(del(*c, waiting("/v1/demonstrations/" + std::to_string(ids[0]))).status, 204);
  EXPECT_EQ(get(*c, "/v1/verbs/counted").body["labels"],
            json({{"success", 2}, {"violation", 2}, {"neither", 1}, {"unlabelled", 1}}));
}

TEST_F(ServerTest, IdempotencyKeyReplaysTheFirstResponse) {
  auto c = daemon_->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "idem"}, {"roles", {"agent", "place"}}}).status, 201);
  const json body{{"label", "success"}, {"trace", go_trace("a", "b", 2)}};
  const httplib::Headers h{{"Idempotency-Key", "upload-42"}};
  auto first = post(*c, waiting("/v1/verbs/idem/demonstrations"), body, h);
  auto again = post(*c, waiting("/v1/verbs/idem/demonstrations"), body, h);
  ASSERT_EQ(first.status, 201);
  ASSERT_EQ(again.status, 201);
  EXPECT_EQ(first.body["id"], again.body["id"]);
  EXPECT_EQ(again.headers.find("Idempotency-Replayed")->second, "true");
  EXPECT_EQ(get(*c, "/v1/verbs/idem").body["demonstrations"], 1);
  EXPECT_EQ(get(*c, "/v1/verbs/idem/model").body["version"], 1);  // trained once
  expect_problem(post(*c, waiting("/v1/verbs/idem/demonstrations"), {{"trace", go_trace("a", "b", 3)}}, h), 422, "Idempotency-Key");
  auto v1 = post(*c, "/v1/verbs", {{"name", "idem2"}}, {{"Idempotency-Key", "verb-1"}});
  auto v2 = post(*c, "/v1/verbs", {{"name", "idem2"}}, {{"Idempotency-Key", "verb-1"}});
  EXPECT_EQ(v1.status, 201);
  EXPECT_EQ(v2.status, 201);  // not 409: a replay
}

TEST_F(ServerTest, RequestIdIsEchoedOrGenerated) {
  auto c = daemon_->client();
  auto given = get(*c, "/v1/verbs", {{"X-Request-ID", "trace-abc.123"}});
  EXPECT_EQ(given.headers.find("X-Request-ID")->second, "trace-abc.123");
  auto made = get(*c, "/v1/verbs");
  ASSERT_NE(made.headers.find("X-Request-ID"), made.headers.end());
  EXPECT_EQ(made.headers.find("X-Request-ID")->second.size(), 32u);
  auto bad = get(*c, "/v1/verbs/nope", {{"X-Request-ID", "my-id"}});
  EXPECT_EQ(bad.body["request_id"], "my-id");
}

TEST_F(ServerTest, OperationsEndpoints) {
  auto c = daemon_->client();
  EXPECT_EQ(get(*c, "/livez").status, 200);
  auto ready = get(*c, "/readyz");
  EXPECT_EQ(ready.status, 200);
  auto doc = get(*c, "/v1/openapi.json");
  ASSERT_EQ(doc.status, 200);
  EXPECT_EQ(doc.body["openapi"], "3.0.3");
  get(*c, "/v1/verbs");
  // A request is counted by the logger, after its response went out: the
  // next request may overtake it, so look again for a moment.
  auto m = c->Get("/metrics");
  for (int i = 0; i < 100 && m && m->body.find("route=\"/v1/verbs\",method=\"GET\"") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    m = c->Get("/metrics");
  }
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 200);
  EXPECT_NE(m->body.find("verbd_http_requests_total{route=\"/v1/verbs\",method=\"GET\",status=\"200\"}"), std::string::npos);
  EXPECT_NE(m->body.find("verbd_http_request_duration_seconds_bucket{route=\"/v1/verbs\",le=\"+Inf\"}"), std::string::npos);
  EXPECT_NE(m->body.find("verbd_demonstrations "), std::string::npos);
  EXPECT_NE(m->body.find("verbd_verbs "), std::string::npos);
  expect_problem(post(*c, "/livez", json::object()), 405);
  expect_problem(get(*c, "/v2/anything"), 404);
}

TEST(ServerRestart, EverythingIsThereAfterARestart) {
  const auto dir = temp_dir("restart");
  json verbs, demos, model;
  {
    Daemon d(dir + "/verbd.db");
    ASSERT_TRUE(d.start());
    auto c = d.client();
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(post(*c, waiting("/v1/verbs/go/demonstrations"),
                     {{"label", i % 2 ? "success" : "violation"}, {"binding", {{"agent", "a"}}}, {"trace", go_trace("a", "b", i + 1)}})
                    .status, 201);
    }
    verbs = get(*c, "/v1/verbs").body;
    demos = get(*c, "/v1/verbs/go/demonstrations").body;
    model = get(*c, "/v1/verbs/go/model").body;
    EXPECT_EQ(d.terminate(), 0);
  }
  Daemon d(dir + "/verbd.db");
  ASSERT_TRUE(d.start());
  auto c = d.client();
  EXPECT_EQ(get(*c, "/v1/verbs").body, verbs);
  EXPECT_EQ(get(*c, "/v1/verbs/go/demonstrations").body, demos);
  EXPECT_EQ(get(*c, "/v1/verbs/go/model").body, model);
  // And it keeps learning where it stopped.
  ASSERT_EQ(post(*c, waiting("/v1/verbs/go/demonstrations"), {{"label", "success"}, {"trace", go_trace("a", "b", 9)}}).status, 201);
  EXPECT_EQ(get(*c, "/v1/verbs/go/model").body["version"], model["version"].get<int>() + 1);
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
