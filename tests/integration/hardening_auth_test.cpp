// Issue #17, finding 6 against the real daemon: a non-loopback --listen
// without keys refuses to start; idempotency keys expire; the Graphviz child
// holds no socket; per-client shares of event connections and streams;
// /v1/verbs and model versions are paged.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daemon.h"
#include "http_util.h"
#include "support/run_binary.h"

namespace verbd::testing {
namespace {

// The verb go(agent, place) with one success demonstration: it has Verb
// FSMs, so it can be rendered and recognized in streams.
void add_go_with_a_machine(httplib::Client& c, const httplib::Headers& h = {}) {
  ASSERT_EQ(post(c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}, h).status, 201);
  ASSERT_EQ(post(c, waiting("/v1/verbs/go/demonstrations"), {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                                                     {"trace", {{"states", go_states("r2", "home", 1)}}}}, h).status, 201);
}

// `verbd serve <args>` for at most `seconds` (then SIGTERM): exit status and output.
CommandResult serve_briefly(const std::string& args, int seconds) {
  return run_shell("timeout " + std::to_string(seconds) + " " + std::string(VERBD_BINARY) + " serve " + args +
                   " --log-level warn 2>&1");
}

// `verbd serve <args>` (with `env` before it) until it says it listens, or
// 60 s pass; then SIGTERM: its output, kept in the file `log`. No fixed time
// to start in: a sanitizer build on a loaded machine may take seconds.
CommandResult serve_until_listening(const std::string& args, const std::string& log, const std::string& env = "") {
  // The log is removed first: the loop's first grep may run before the
  // background job has truncated it, and read the last daemon's line.
  return run_shell("rm -f " + log + "; " + env + " " + std::string(VERBD_BINARY) + " serve " + args +
                   " --log-level warn > " + log +
                   " 2>&1 & pid=$!; for i in $(seq 600); do grep -qs 'verbd listening' " + log +
                   " && break; kill -0 $pid 2>/dev/null || break; sleep 0.1; done; kill $pid 2>/dev/null; wait $pid; cat " +
                   log);
}

TEST(ListenWithoutKeys, ANonLoopbackAddressWithoutKeysRefusesToStart) {
  const auto dir = temp_dir("listen");
  for (const char* listen : {"0.0.0.0:0", "[::]:0"}) {
    auto r = serve_briefly("--listen '" + std::string(listen) + "' --db " + dir + "/a.db", 10);
    EXPECT_EQ(r.status, 1) << listen << ": " << r.out;  // 124 would mean it served
    EXPECT_NE(r.out.find("no --api-keys were given"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--allow-unauthenticated"), std::string::npos) << r.out;
  }
  // The environment twin of --listen is held to the same rule.
  auto env = run_shell("VERBD_LISTEN=0.0.0.0:0 timeout 10 " + std::string(VERBD_BINARY) + " serve --db " + dir +
                       "/a.db 2>&1");
  EXPECT_EQ(env.status, 1) << env.out;
  std::filesystem::remove_all(dir);
}

TEST(ListenWithoutKeys, TheFlagOrAKeyFileLetsItStart) {
  const auto dir = temp_dir("listen-ok");
  {
    std::ofstream keys(dir + "/keys");
    keys << "write ops 0123456789abcdef-write\n";
  }
  for (const std::string& extra : {std::string("--allow-unauthenticated"), "--api-keys " + dir + "/keys"}) {
    auto r = serve_until_listening("--listen 0.0.0.0:0 --db " + dir + "/b.db " + extra, dir + "/log");
    EXPECT_NE(r.out.find("verbd listening on http://0.0.0.0:"), std::string::npos) << extra << ": " << r.out;
  }
  auto env = serve_until_listening("--listen 0.0.0.0:0 --db " + dir + "/b.db", dir + "/log",
                                   "VERBD_ALLOW_UNAUTHENTICATED=true");
  EXPECT_NE(env.out.find("verbd listening on http://0.0.0.0:"), std::string::npos) << env.out;
  // Loopback needs neither.
  auto local = serve_until_listening("--listen 127.0.0.1:0 --db " + dir + "/b.db", dir + "/log");
  EXPECT_NE(local.out.find("verbd listening on http://127.0.0.1:"), std::string::npos) << local.out;
  std::filesystem::remove_all(dir);
}

TEST(IdempotencyTtl, AKeyReusedAfterItExpiredIsANewRequest) {
  const auto dir = temp_dir("idem-ttl");
  // 3 s: the replay and the 422 below come after the first write's fsync,
  // inside the TTL on a slow disk too.
  Daemon d(dir + "/verbd.db", {"--idempotency-ttl-seconds", "3"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  const httplib::Headers key{{"Idempotency-Key", "create-once-0001"}};
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent"}}}, key).status, 201);
  // Within the TTL: a replay, or 422 for another body.
  auto replayed = post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent"}}}, key);
  EXPECT_EQ(replayed.status, 201);
  EXPECT_EQ(replayed.headers.count("Idempotency-Replayed"), 1u);
  expect_problem(post(*c, "/v1/verbs", {{"name", "go2"}, {"roles", {"agent"}}}, key), 422, "Idempotency-Key");
  std::this_thread::sleep_for(std::chrono::milliseconds(4200));
  // Expired: the same key with another body creates.
  auto fresh = post(*c, "/v1/verbs", {{"name", "go2"}, {"roles", {"agent"}}}, key);
  EXPECT_EQ(fresh.status, 201) << fresh.body.dump();
  EXPECT_EQ(fresh.headers.count("Idempotency-Replayed"), 0u);
  EXPECT_EQ(get(*c, "/v1/verbs/go2").status, 200);
  std::filesystem::remove_all(dir);
}

// A fake `dot` first on the PATH writes where each of its descriptors
// points; rendering an SVG while the daemon holds its listening socket and
// the client's connection must show none of them.
TEST(GraphvizChild, InheritsNoSocket) {
  const auto dir = temp_dir("dot-fds");
  const std::string fake = dir + "/bin";
  std::filesystem::create_directories(fake);
  const std::string report = dir + "/fds.txt";
  {
    std::ofstream dot(fake + "/dot");
    dot << "#!/bin/sh\n"
           "for f in /proc/$$/fd/*; do echo \"$f $(readlink $f)\"; done > " << report << ".tmp\n"
           "mv " << report << ".tmp " << report << "\n"
           "cat > /dev/null\n"
           "echo '<svg xmlns=\"http://www.w3.org/2000/svg\"/>'\n";
  }
  ASSERT_EQ(chmod((fake + "/dot").c_str(), 0755), 0);
  const char* path = std::getenv("PATH");
  Daemon d(dir + "/verbd.db");
  ASSERT_TRUE(start_with_path(d, fake + ":" + (path != nullptr ? path : "/usr/bin:/bin")));
  auto c = d.client();
  add_go_with_a_machine(*c);
  // Other connections stay open meanwhile: their sockets must not leak either.
  auto other = d.client();
  other->set_keep_alive(true);
  ASSERT_EQ(other->Get("/livez")->status, 200);
  auto svg = c->Get("/v1/verbs/go/model?kind=vfsm&format=svg");
  ASSERT_TRUE(svg);
  EXPECT_EQ(svg->status, 200) << svg->body;
  std::ifstream in(report);
  ASSERT_TRUE(in.good()) << "the fake dot did not run";
  std::string line, all;
  int fds = 0;
  while (std::getline(in, line)) {
    all += line + "\n";
    ++fds;
    EXPECT_EQ(line.find("socket:"), std::string::npos) << line;
    EXPECT_EQ(line.find("verbd.db"), std::string::npos) << line;
  }
  EXPECT_GE(fds, 3) << all;  // stdin, stdout, stderr at least
  std::filesystem::remove_all(dir);
}

// Opens an SSE request on its own thread; status 0 while it is open.
struct OpenEvents {
  std::atomic<int> status{0};
  std::unique_ptr<httplib::Client> client;
  std::thread thread;
  OpenEvents(const Daemon& d, const std::string& path, const httplib::Headers& h) : client(d.client()) {
    thread = std::thread([this, path, h] {
      auto res = client->Get(path, h, [](const char*, std::size_t) { return true; });
      status = res ? res->status : -1;
    });
  }
  ~OpenEvents() {
    client->stop();
    thread.join();
  }
};

class ClientQuotas : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir("quotas");
    std::ofstream keys(dir_ + "/keys");
    keys << "write alice 0123456789abcdef-alice\nwrite bob 0123456789abcdef-bob00\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
  const httplib::Headers alice_{{"Authorization", "Bearer 0123456789abcdef-alice"}};
  const httplib::Headers bob_{{"Authorization", "Bearer 0123456789abcdef-bob00"}};
};

int connections_of(httplib::Client& c, const std::string& id, const httplib::Headers& h) {
  auto s = get(c, "/v1/streams/" + id, h);
  return s.status == 200 ? s.body["event_connections"].get<int>() : -1;
}

bool wait_for_connections(httplib::Client& c, const std::string& id, const httplib::Headers& h, int n) {
  for (int i = 0; i < 300; ++i) {
    if (connections_of(c, id, h) == n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// One key cannot take every event connection: past its share (half of
// --max-event-connections by default) it gets 429; another key still gets in.
TEST_F(ClientQuotas, OneKeyCannotTakeEveryEventConnection) {
  Daemon d(dir_ + "/verbd.db", {"--api-keys", dir_ + "/keys", "--max-event-connections", "4"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  add_go_with_a_machine(*c, alice_);
  auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}}, alice_);
  ASSERT_EQ(s.status, 201) << s.body.dump();
  const std::string id = s.body["id"];
  const std::string events = "/v1/streams/" + id + "/events";
  {
    OpenEvents a1(d, events, alice_), a2(d, events, alice_);
    ASSERT_TRUE(wait_for_connections(*c, id, alice_, 2));
    auto refused = get(*c, events, alice_);
    expect_problem(refused, 429);
    EXPECT_EQ(refused.body["type"].get<std::string>().find("client-event-share-taken") != std::string::npos, true)
        << refused.body.dump();
    EXPECT_EQ(refused.headers.count("Retry-After"), 1u);
    EXPECT_NE(refused.body["detail"].get<std::string>().find("--max-event-connections-per-client"), std::string::npos);
    // Bob's share is his own.
    OpenEvents b1(d, events, bob_);
    EXPECT_TRUE(wait_for_connections(*c, id, bob_, 3));
    EXPECT_EQ(b1.status.load(), 0);
  }
  ASSERT_EQ(del(*c, "/v1/streams/" + id, alice_).status, 204);
}

// Without keys the share is per remote address, and streams have a share too.
TEST_F(ClientQuotas, WithoutKeysTheShareIsPerAddressAndCoversStreams) {
  Daemon d(dir_ + "/verbd.db", {"--max-event-connections", "4", "--max-streams", "4"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  add_go_with_a_machine(*c);
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) {
    auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}});
    ASSERT_EQ(s.status, 201) << s.body.dump();
    ids.push_back(s.body["id"]);
  }
  auto third = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  expect_problem(third, 429);
  EXPECT_EQ(third.headers.count("Retry-After"), 1u);
  EXPECT_NE(third.body["detail"].get<std::string>().find("--max-streams-per-client"), std::string::npos) << third.body.dump();
  // Closing one frees its place.
  ASSERT_EQ(del(*c, "/v1/streams/" + ids[0]).status, 204);
  auto again = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(again.status, 201) << again.body.dump();
  ids[0] = again.body["id"];

  const std::string events = "/v1/streams/" + ids[1] + "/events";
  {
    OpenEvents e1(d, events, {}), e2(d, events, {});
    ASSERT_TRUE(wait_for_connections(*c, ids[1], {}, 2));
    expect_problem(get(*c, events), 429);
  }
  for (const auto& id : ids) ASSERT_EQ(del(*c, "/v1/streams/" + id).status, 204);
}

TEST(Paging, VerbsAndModelVersionsComeAPageAtATime) {
  const auto dir = temp_dir("paging");
  Daemon d(dir + "/verbd.db");
  ASSERT_TRUE(d.start());
  auto c = d.client();
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "v" + std::to_string(i)}, {"roles", {"agent", "place"}}}).status, 201);
  }
  std::vector<std::string> names;
  std::string path = "/v1/verbs?page_size=2";
  for (int pages = 0; pages < 5; ++pages) {
    auto p = get(*c, path);
    ASSERT_EQ(p.status, 200) << p.body.dump();
    EXPECT_LE(p.body["verbs"].size(), 2u);
    for (const auto& v : p.body["verbs"]) names.push_back(v["name"]);
    if (p.body["next_page_token"].is_null()) break;
    path = "/v1/verbs?page_size=2&page_token=" + p.body["next_page_token"].get<std::string>();
  }
  EXPECT_EQ(names, (std::vector<std::string>{"v0", "v1", "v2", "v3", "v4"}));
  auto all = get(*c, "/v1/verbs");
  EXPECT_EQ(all.body["verbs"].size(), 5u);
  EXPECT_TRUE(all.body["next_page_token"].is_null());
  expect_problem(get(*c, "/v1/verbs?page_size=0"), 422, "page_size");
  expect_problem(get(*c, "/v1/verbs?page_size=501"), 422, "page_size");
  expect_problem(get(*c, "/v1/verbs?page_token=zz"), 422, "page_token");

  for (int n = 1; n <= 3; ++n) {
    ASSERT_EQ(post(*c, waiting("/v1/verbs/v0/demonstrations"), {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                                                        {"trace", {{"states", go_states("r2", "home", n)}}}}).status, 201);
  }
  auto first = get(*c, "/v1/verbs/v0/model/versions?page_size=2");
  ASSERT_EQ(first.status, 200) << first.body.dump();
  ASSERT_EQ(first.body["versions"].size(), 2u);
  EXPECT_EQ(first.body["versions"][0]["version"], 1);
  ASSERT_TRUE(first.body["next_page_token"].is_string());
  auto rest = get(*c, "/v1/verbs/v0/model/versions?page_size=2&page_token=" + first.body["next_page_token"].get<std::string>());
  ASSERT_EQ(rest.status, 200);
  ASSERT_EQ(rest.body["versions"].size(), 1u);
  EXPECT_EQ(rest.body["versions"][0]["version"], 3);
  EXPECT_TRUE(rest.body["next_page_token"].is_null());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
