// Verb FSMs, recognition and live recognition over HTTP against the real
// daemon: the stored machines (json, dot, svg) and their versions,
// POST /v1/recognize with and without a binding, streams with SSE events,
// resumption, expiry, the bound on event connections, and bad input.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "shared_daemon.h"

namespace verbd::testing {
namespace {


// Reached the place, then left it: a violation of go.
json leave_states(const std::string& agent, const std::string& place) {
  return json::array({json::array({"Collision(" + agent + "," + place + ")"}),
                      json::array({"Behind(" + agent + "," + place + ")", "DistanceIncreased(" + agent + "," + place + ")"})});
}

class RecognizeTest : public SharedDaemonTest<RecognizeTest> {
 protected:
  static void SetUpTestSuite() {
    // Streams idle out after the default 10 minutes here, so that no wait of
    // these tests on a slow machine expires one; expiry has a daemon of its
    // own (StreamExpiry).
    ASSERT_TRUE(start_daemon("recognize", {"--max-event-connections", "1"}));
    auto c = daemon_->client();
    ASSERT_TRUE(teach_go(*c));
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "bare"}, {"roles", {"agent"}}}).status, 201);
  }
};

TEST_F(RecognizeTest, VfsmModelsAreStoredVersionedAndRendered) {
  auto c = daemon_->client();
  auto m = get(*c, "/v1/verbs/go/model?kind=vfsm");
  ASSERT_EQ(m.status, 200) << m.body.dump();
  EXPECT_EQ(m.body["kind"], "vfsm");
  EXPECT_EQ(m.body["verb"], "go");
  EXPECT_EQ(m.body["positive"]["trained_on"].size(), 3u);
  EXPECT_EQ(m.body["positive"]["learner"], "sig");
  EXPECT_GT(m.body["positive"]["machine"]["nodes"].get<int>(), 1);
  // What the demonstrations did at each stage, for the planner.
  ASSERT_TRUE(m.body["positive"]["machine"].contains("stages")) << m.body.dump();
  ASSERT_FALSE(m.body["positive"]["machine"]["stages"].empty());
  EXPECT_GT(m.body["positive"]["machine"]["stages"][0]["steps"].get<int>(), 0);
  EXPECT_TRUE(m.body["negative"]["trained_on"].empty());
  const auto pos_version = m.body["positive"]["version"].get<int>();
  const auto neg_version = m.body["negative"]["version"].get<int>();

  // An unlabelled upload changes no machine; a violation changes only the negative.
  ASSERT_EQ(post(*c, waiting("/v1/verbs/go/demonstrations"), {{"binding", {{"agent", "r2"}}}, {"trace", {{"states", leave_states("r2", "home")}}}}).status, 201);
  auto same = get(*c, "/v1/verbs/go/model?kind=vfsm");
  EXPECT_EQ(same.body["version"], m.body["version"]);
  auto v = post(*c, waiting("/v1/verbs/go/demonstrations"),
                {{"label", "violation"}, {"binding", {{"agent", "r2"}, {"place", "home"}}}, {"trace", {{"states", leave_states("r2", "home")}}}});
  ASSERT_EQ(v.status, 201);
  auto after = get(*c, "/v1/verbs/go/model?kind=vfsm");
  EXPECT_EQ(after.body["positive"]["version"].get<int>(), pos_version);
  EXPECT_EQ(after.body["negative"]["version"].get<int>(), neg_version + 1);
  EXPECT_EQ(after.body["negative"]["trained_on"], json::array({v.body["id"]}));
  EXPECT_GT(after.body["version"].get<int>(), m.body["version"].get<int>());
  auto versions = get(*c, "/v1/verbs/go/model/versions?kind=vfsm-negative");
  ASSERT_EQ(versions.status, 200);
  EXPECT_EQ(versions.body["versions"].size(), 2u);

  // Relabelling the violation as neither retrains the negative machine (empty again).
  ASSERT_EQ(put(*c, waiting("/v1/demonstrations/" + std::to_string(v.body["id"].get<int>()) + "/label"), {{"label", "neither"}}).status, 200);
  auto relabelled = get(*c, "/v1/verbs/go/model?kind=vfsm");
  EXPECT_TRUE(relabelled.body["negative"]["trained_on"].empty());
  EXPECT_EQ(relabelled.body["negative"]["version"].get<int>(), neg_version + 2);

  auto dot = c->Get("/v1/verbs/go/model?kind=vfsm&format=dot");
  ASSERT_TRUE(dot);
  EXPECT_EQ(dot->status, 200);
  EXPECT_EQ(dot->get_header_value("Content-Type").rfind("text/vnd.graphviz", 0), 0u);
  EXPECT_NE(dot->body.find("digraph"), std::string::npos);
  EXPECT_NE(dot->body.find("cluster_p"), std::string::npos);
  EXPECT_NE(dot->body.find("Collision(agent,place)"), std::string::npos);

  auto svg = c->Get("/v1/verbs/go/model?kind=vfsm&format=svg");
  ASSERT_TRUE(svg);
  if (std::filesystem::exists("/usr/bin/dot")) {
    EXPECT_EQ(svg->status, 200) << svg->body;
    EXPECT_EQ(svg->get_header_value("Content-Type"), "image/svg+xml");
    EXPECT_NE(svg->body.find("<svg"), std::string::npos);
  } else {
    EXPECT_EQ(svg->status, 503);
  }

  expect_problem(get(*c, "/v1/verbs/go/model?kind=vfsm&format=png"), 422, "format");
  expect_problem(get(*c, "/v1/verbs/go/model?kind=fsm"), 422, "kind");
  expect_problem(get(*c, "/v1/verbs/nope/model?kind=vfsm"), 404);
  expect_problem(get(*c, "/v1/verbs/bare/model?kind=vfsm"), 404);
}

TEST_F(RecognizeTest, RecognizeFindsWhenAndWho) {
  auto c = daemon_->client();
  const json trace{{"states", go_states("wall-e", "box", 2)}};
  auto r = post(*c, "/v1/recognize", {{"trace", trace}, {"verbs", {"go"}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  ASSERT_EQ(r.body["occurrences"].size(), 1u) << r.body.dump();
  const auto& o = r.body["occurrences"][0];
  EXPECT_EQ(o["verb"], "go");
  EXPECT_EQ(o["binding"], json({{"agent", "wall-e"}, {"place", "box"}}));
  EXPECT_EQ(o["end"], 2);  // the trace is collapsed: 3 distinct states, the collision at step 2
  // The demonstrations end in a contact, so the machine is that contact (the
  // approach facing the place is incidental): it starts where it ends.
  EXPECT_EQ(o["start"], 2);
  EXPECT_EQ(r.body["bindings_searched"], 2);  // (wall-e, box) and (box, wall-e)

  // A partial binding fixes a role; the occurrence mid-trace keeps its steps.
  json later = json::array({json::array({"Noise(x)"}), json::array({"Noise(x)"})});
  for (const auto& s : trace["states"]) later.push_back(s);
  auto b = post(*c, "/v1/recognize", {{"trace", {{"states", later}}}, {"binding", {{"agent", "wall-e"}}}});
  ASSERT_EQ(b.status, 200) << b.body.dump();
  ASSERT_EQ(b.body["occurrences"].size(), 1u) << b.body.dump();
  EXPECT_EQ(b.body["occurrences"][0]["end"], 3);  // collapsed: Noise, then the three states
  EXPECT_EQ(b.body["occurrences"][0]["start"], 3);

  // A trace of something else — the agent approaches and turns away without
  // touching the place: nothing.
  const json turned = json::array({json::array({"InFrontOf(wall-e,box)"}),
                                   json::array({"InFrontOf(wall-e,box)", "DistanceDecreased(wall-e,box)"}),
                                   json::array({"Behind(wall-e,box)", "DistanceIncreased(wall-e,box)"})});
  auto none = post(*c, "/v1/recognize", {{"trace", {{"states", turned}}}, {"verbs", {"go"}}});
  ASSERT_EQ(none.status, 200);
  EXPECT_TRUE(none.body["occurrences"].empty());
}

TEST_F(RecognizeTest, RivalAssignmentsOfTheSameObjectsReportTheOneThatFits) {
  // The contact holds both ways, as the simulator and tracks give it: the
  // machine (the touch) accepts (agent=wall-e, place=box) and (agent=box,
  // place=wall-e) alike. The second lifts InFrontOf(wall-e,box) to
  // InFrontOf(place,agent), which no demonstration held: only the first is
  // reported, offline and live.
  auto c = daemon_->client();
  const json states = json::array({json::array({"InFrontOf(wall-e,box)"}),
                                   json::array({"InFrontOf(wall-e,box)", "DistanceDecreased(wall-e,box)",
                                                "DistanceDecreased(box,wall-e)"}),
                                   json::array({"Collision(wall-e,box)", "Collision(box,wall-e)"})});
  auto r = post(*c, "/v1/recognize", {{"trace", {{"states", states}}}, {"verbs", {"go"}}});
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["bindings_searched"], 2);
  ASSERT_EQ(r.body["occurrences"].size(), 1u) << r.body.dump();
  EXPECT_EQ(r.body["occurrences"][0]["binding"], json({{"agent", "wall-e"}, {"place", "box"}}));

  auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  auto pushed = post(*c, "/v1/streams/" + s.body["id"].get<std::string>() + "/states", {{"states", states}});
  ASSERT_EQ(pushed.status, 200) << pushed.body.dump();
  EXPECT_EQ(pushed.body["recognizers"], 2);
  int accepted = 0;
  for (const auto& e : pushed.body["events"]) {
    if (e["event"] != "accepted") continue;
    ++accepted;
    EXPECT_EQ(e["binding"], json({{"agent", "wall-e"}, {"place", "box"}})) << pushed.body.dump();
  }
  EXPECT_EQ(accepted, 1) << pushed.body.dump();
}

TEST_F(RecognizeTest, RecognizeBadInput) {
  auto c = daemon_->client();
  const json trace{{"states", go_states("wall-e", "box", 2)}};
  expect_problem(post(*c, "/v1/recognize", {{"trace", trace}, {"verbs", {"go", "nope"}}}), 404, "verbs[1]");
  expect_problem(post(*c, "/v1/recognize", {{"trace", trace}, {"verbs", {"bare"}}}), 409, "verbs[0]");
  expect_problem(post(*c, "/v1/recognize", {{"trace", trace}, {"binding", {{"agent", "nobody"}}}}), 422, "binding.agent");
  expect_problem(post(*c, "/v1/recognize", {{"trace", trace}, {"binding", {{"pilot", "wall-e"}}}}), 422, "binding.pilot");
  expect_problem(post(*c, "/v1/recognize", {{"verbs", {"go"}}}), 422, "trace");
  expect_problem(post(*c, "/v1/recognize", {{"trace", {{"states", {{1}}}}}}), 422, "trace.states[0][0]");
  expect_problem(post(*c, "/v1/recognize", {{"trace", trace}, {"extra", 1}}), 422, "extra");
  expect_problem(post_raw(*c, "/v1/recognize", "{not json", "application/json"), 400);
  // Too many objects for the binding search.
  json wide = json::array();
  json state = json::array();
  for (int i = 0; i < 120; ++i) state.push_back("Near(o" + std::to_string(i) + ",p" + std::to_string(i) + ")");
  wide.push_back(state);
  expect_problem(post(*c, "/v1/recognize", {{"trace", {{"states", wide}}}, {"verbs", {"go"}}}), 422, "binding");
}

// Reads a stream's SSE events on its own thread until the server ends them.
// Reads an SSE response on its own thread. A reader left running when a
// test fails is stopped (its connection closed) and joined.
struct SseReader {
  std::string text;
  int status = 0;
  std::atomic<bool> done{false};
  std::unique_ptr<httplib::Client> client;
  std::thread thread;
  SseReader(const Daemon& d, const std::string& path, const httplib::Headers& h = {}) : client(d.client()) {
    client->set_read_timeout(20, 0);
    thread = std::thread([this, path, h] {
      auto res = client->Get(path, h, [this](const char* data, std::size_t n) {
        text.append(data, n);
        return true;
      });
      if (res) status = res->status;
      done = true;
    });
  }
  ~SseReader() {
    if (!thread.joinable()) return;
    client->stop();
    thread.join();
  }
  void join() { thread.join(); }
};

int event_connections(httplib::Client& c, const std::string& id) {
  auto s = get(c, "/v1/streams/" + id);
  return s.status == 200 ? s.body["event_connections"].get<int>() : -1;
}

bool wait_for_connection(httplib::Client& c, const std::string& id) {
  for (int i = 0; i < 200; ++i) {
    if (event_connections(c, id) == 1) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST_F(RecognizeTest, LiveRecognitionWithEventsAndResume) {
  auto c = daemon_->client();
  auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}, {"binding", {{"agent", "r9"}}}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  const std::string id = s.body["id"];
  const std::string base = "/v1/streams/" + id;

  std::vector<json> events;
  const json states = go_states("r9", "dock", 2);
  auto first = post(*c, base + "/states", {{"state", states[0]}});
  ASSERT_EQ(first.status, 200) << first.body.dump();
  for (auto& e : first.body["events"]) events.push_back(e);
  json rest = json::array();
  for (std::size_t i = 1; i < states.size(); ++i) rest.push_back(states[i]);
  auto more = post(*c, base + "/states", {{"states", rest}});
  ASSERT_EQ(more.status, 200) << more.body.dump();
  EXPECT_EQ(more.body["steps"], 4);
  for (auto& e : more.body["events"]) events.push_back(e);
  bool accepted = false;
  for (const auto& e : events) {
    if (e["event"] == "accepted") {
      accepted = true;
      EXPECT_EQ(e["step"], 3);
      EXPECT_EQ(e["binding"], json({{"agent", "r9"}, {"place", "dock"}}));
    }
  }
  EXPECT_TRUE(accepted) << json(events).dump();
  ASSERT_FALSE(events.empty());

  // SSE: every buffered event, with ids, then the end when the stream closes.
  {
    SseReader all(*daemon_, base + "/events");
    ASSERT_TRUE(wait_for_connection(*c, id));
    ASSERT_EQ(del(*c, base).status, 204);
    all.join();
    EXPECT_EQ(all.status, 200);
    EXPECT_NE(all.text.find("id: 1\n"), std::string::npos) << all.text;
    EXPECT_NE(all.text.find("event: accepted\n"), std::string::npos) << all.text;
    EXPECT_NE(all.text.find("id: " + std::to_string(events.size()) + "\n"), std::string::npos);
  }
  // Closed: states and events are refused.
  expect_problem(post(*c, base + "/states", {{"state", states[0]}}), 404, "id");
  expect_problem(get(*c, base + "/events"), 404, "id");
  expect_problem(del(*c, base), 404);

  // Resume after an event id.
  auto s2 = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(s2.status, 201);
  const std::string base2 = "/v1/streams/" + s2.body["id"].get<std::string>();
  auto p2 = post(*c, base2 + "/states", {{"states", go_states("r9", "dock", 1)}});
  ASSERT_EQ(p2.status, 200);
  const auto n = p2.body["events"].size();
  ASSERT_GE(n, 2u);
  {
    SseReader resumed(*daemon_, base2 + "/events", {{"Last-Event-ID", "1"}});
    ASSERT_TRUE(wait_for_connection(*c, s2.body["id"]));
    ASSERT_EQ(del(*c, base2).status, 204);
    resumed.join();
    EXPECT_EQ(resumed.text.find("id: 1\n"), std::string::npos) << resumed.text;
    EXPECT_NE(resumed.text.find("id: 2\n"), std::string::npos) << resumed.text;
  }
}

TEST_F(RecognizeTest, EventConnectionsAreBounded) {
  auto c = daemon_->client();
  auto a = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(a.status, 201);
  const std::string ida = a.body["id"];
  SseReader open(*daemon_, "/v1/streams/" + ida + "/events");
  ASSERT_TRUE(wait_for_connection(*c, ida));
  auto b = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(b.status, 201);
  const std::string idb = b.body["id"];
  auto refused = get(*c, "/v1/streams/" + idb + "/events");
  expect_problem(refused, 503);
  EXPECT_FALSE(refused.headers.find("Retry-After") == refused.headers.end());
  // Closing the first stream ends its connection.
  ASSERT_EQ(del(*c, "/v1/streams/" + ida).status, 204);
  open.join();
  EXPECT_EQ(open.status, 200);
  // With the connection gone, a new one is accepted (then ended by closing).
  // The server frees the slot just after the first response ends: retry a
  // 503 for a while.
  std::unique_ptr<SseReader> again;
  for (int attempt = 0; attempt < 50; ++attempt) {
    again = std::make_unique<SseReader>(*daemon_, "/v1/streams/" + idb + "/events");
    if (wait_for_connection(*c, idb)) break;
    again->join();
    ASSERT_EQ(again->status, 503) << again->text;
    again.reset();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(again) << "a second event connection was never accepted";
  ASSERT_EQ(del(*c, "/v1/streams/" + idb).status, 204);
  again->join();
  EXPECT_EQ(again->status, 200);
}

TEST_F(RecognizeTest, StreamBadInput) {
  auto c = daemon_->client();
  expect_problem(post(*c, "/v1/streams", {{"verbs", {"nope"}}}), 404, "verbs[0]");
  expect_problem(post(*c, "/v1/streams", {{"verbs", {"go"}}, {"binding", {{"pilot", "x"}}}}), 422, "binding.pilot");
  expect_problem(post(*c, "/v1/streams", {{"binding", "r2"}}), 422, "binding");
  expect_problem(post(*c, "/v1/streams/0123456789abcdef0123456789abcdef/states", {{"state", {"A(x)"}}}), 404, "id");
  expect_problem(get(*c, "/v1/streams/unknown/events"), 404, "id");
  auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(s.status, 201);
  const std::string base = "/v1/streams/" + s.body["id"].get<std::string>();
  expect_problem(post(*c, base + "/states", {{"states", json::array()}}), 422, "states");
  expect_problem(post(*c, base + "/states", {{"states", json::array({json::array({"A(x)", 3})})}}), 422, "states[0][1]");
  expect_problem(post(*c, base + "/states", {{"state", {"A(x)"}}, {"states", {{"A(x)"}}}}), 422, "states");
  expect_problem(get(*c, base + "/events", {{"Last-Event-ID", "x"}}), 400, "Last-Event-ID");
  ASSERT_EQ(del(*c, base).status, 204);
}

// On a fresh daemon: verb go taught (teach_go), and a stream recognizing
// it; the stream's id ("" when a step failed).
std::string go_stream(httplib::Client& c) {
  if (!teach_go(c)) return "";
  auto s = post(c, "/v1/streams", {{"verbs", {"go"}}});
  return s.status == 201 ? s.body["id"].get<std::string>() : "";
}

// A stream with no states posted and no event connection for
// --stream-idle-seconds is gone (a state posted then is refused, 404).
TEST(StreamExpiry, AnIdleStreamExpires) {
  const std::string dir = temp_dir("recognize-idle");
  {
    Daemon d(dir + "/verbd.db", {"--stream-idle-seconds", "1"});
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const std::string base = "/v1/streams/" + go_stream(*c);
    ASSERT_NE(base, "/v1/streams/");
    std::this_thread::sleep_for(std::chrono::milliseconds(1300));
    expect_problem(post(*c, base + "/states", {{"state", {"InFrontOf(a,b)"}}}), 404, "id");
  }
  std::filesystem::remove_all(dir);
}

// SIGTERM ends open event connections: the daemon exits promptly, 0.
TEST(RecognizeShutdown, OpenEventConnectionsDoNotHoldUpSigterm) {
  const std::string dir = temp_dir("recognize-stop");
  {
    Daemon d(dir + "/verbd.db");
    ASSERT_TRUE(d.start());
    auto c = d.client();
    const std::string id = go_stream(*c);
    ASSERT_FALSE(id.empty());
    SseReader open(d, "/v1/streams/" + id + "/events");
    ASSERT_TRUE(wait_for_connection(*c, id));
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(d.terminate(std::chrono::milliseconds(8000)), 0);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4));
    open.join();
  }
  std::filesystem::remove_all(dir);
}

// Without Graphviz on the PATH, SVG is a 503 problem; DOT still works.
TEST(RecognizeGraphviz, SvgWithoutGraphvizIs503) {
  const std::string dir = temp_dir("recognize-nodot");
  {
    Daemon d(dir + "/verbd.db");
    ASSERT_TRUE(start_with_path(d, "/nonexistent"));
    auto c = d.client();
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
    ASSERT_EQ(post(*c, waiting("/v1/verbs/go/demonstrations"), {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                                                        {"trace", {{"states", go_states("r2", "home", 1)}}}}).status, 201);
    auto svg = get(*c, "/v1/verbs/go/model?kind=vfsm&format=svg");
    expect_problem(svg, 503, "format");
    EXPECT_FALSE(svg.headers.find("Retry-After") == svg.headers.end());
    EXPECT_EQ(c->Get("/v1/verbs/go/model?kind=vfsm&format=dot")->status, 200);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
