// The HTTP edge against hostile clients (issue #17, findings 3 and 4, and
// close-on-exec): slow senders, huge request lines and header blocks,
// multi-range requests, bodies the daemon must not read, pipelined requests
// hidden in refused bodies, more connections than threads, event streams at
// their limit. Each test talks raw TCP to a real `verbd serve`.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <map>
#include <sstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "integration/daemon.h"
#include "integration/http_util.h"

namespace verbd::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::unique_ptr<Daemon> start(const std::string& tag, std::vector<std::string> extra = {}) {
  auto d = std::make_unique<Daemon>(temp_dir(tag) + "/verbd.db", std::move(extra));
  if (!d->start()) return nullptr;
  return d;
}

// A client that sent part of a request head and sends one byte a second.
class SlowSender {
 public:
  explicit SlowSender(int port) : conn_(port) {
    conn_.send_all("GET /livez HTTP/1.1\r\nHost: x\r\nX-Slow: ");
    thread_ = std::thread([this] {
      while (!stop_) {
        for (int i = 0; i < 10 && !stop_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        if (conn_.readable(0) || !conn_.send_all("a")) break;
      }
      if (!stop_) answer_ = conn_.read_response(1000);
      done_ = true;
    });
  }
  ~SlowSender() {
    stop_ = true;
    thread_.join();
  }
  bool done() const { return done_; }
  const std::string& answer() const { return answer_; }

 private:
  RawConnection conn_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> done_{false};
  std::string answer_;
  std::thread thread_;
};

// GET /livez on a new connection: the status, 0 when no answer within `seconds`.
int livez(const Daemon& d, int seconds) {
  auto c = d.client();
  c->set_read_timeout(seconds, 0);
  c->set_write_timeout(seconds, 0);
  auto r = c->Get("/livez");
  return r ? r->status : 0;
}

TEST(Edge, SixteenSlowSendersLeaveRoomForLivezWithDefaultThreads) {
  // The finding: 16 sockets sending a byte every few seconds took every
  // thread of the default pool of 16; the default is 512 now (checked in
  // --help) and is given explicitly, as tests run with 8 otherwise.
  auto d = start("edge-slow-default", {"--http-threads", "512"});
  ASSERT_TRUE(d);
  {
    // The default, read back from --help, is what this test relies on.
    FILE* p = popen((std::string(VERBD_BINARY) + " serve --help").c_str(), "r");
    std::string help;
    char buf[4096];
    while (p && std::fgets(buf, sizeof buf, p)) help += buf;
    if (p) pclose(p);
    EXPECT_NE(help.find("--http-threads INT:INT in [1 - 1024]=512"), std::string::npos) << help;
  }
  std::vector<std::unique_ptr<SlowSender>> slow;
  for (int i = 0; i < 20; ++i) slow.push_back(std::make_unique<SlowSender>(d->port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto t0 = Clock::now();
  EXPECT_EQ(livez(*d, 5), 200);
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(5));
}

TEST(Edge, SlowSendersAreCutOffAtTheRequestDeadline) {
  // More slow senders than threads: each is cut off when its request has
  // not arrived after --request-timeout-seconds, so /livez gets through.
  auto d = start("edge-slow", {"--http-threads", "8", "--max-event-connections", "1", "--request-timeout-seconds", "2"});
  ASSERT_TRUE(d);
  std::vector<std::unique_ptr<SlowSender>> slow;
  for (int i = 0; i < 16; ++i) slow.push_back(std::make_unique<SlowSender>(d->port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = Clock::now();
  int status = 0;
  while (status != 200 && Clock::now() - t0 < std::chrono::seconds(10)) {
    status = livez(*d, 10);
    if (status != 200) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  EXPECT_EQ(status, 200);
  // Every slow sender was answered (408 at the deadline, or 503 when it
  // found no free thread) and its connection closed.
  for (int i = 0; i < 100 && !std::all_of(slow.begin(), slow.end(), [](auto& s) { return s->done(); }); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  int timed_out = 0;
  for (auto& s : slow) {
    ASSERT_TRUE(s->done());
    const int st = status_of(s->answer());
    EXPECT_TRUE(st == 408 || st == 503) << s->answer();
    timed_out += st == 408;
  }
  EXPECT_GE(timed_out, 8);
}

TEST(Edge, HugeRequestLineIsRefusedWithoutBeingRead) {
  auto d = start("edge-line");
  ASSERT_TRUE(d);
  const double before = rss_mib(d->pid());
  // 300 MiB of request target.
  const auto f = flood(d->port(), "GET /", std::string(1 << 16, 'a'), std::size_t{300} << 20);
  EXPECT_EQ(status_of(f.answer), 414) << f.answer.substr(0, 200);
  EXPECT_LT(f.sent, std::size_t{64} << 20);
  EXPECT_LT(rss_mib(d->pid()), before + 64) << "before: " << before;
  EXPECT_EQ(livez(*d, 5), 200);
}

TEST(Edge, ATransportRefusalNamesItsPathAndRequest) {
  auto d = start("edge-ids");
  ASSERT_TRUE(d);
  // 413 before the body is read: the path is known, the client sent no id.
  RawConnection conn(d->port());
  ASSERT_TRUE(conn.send_all("POST /v1/classify HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                            "Content-Length: 999999999999\r\n\r\n"));
  const std::string raw = conn.read_response();
  EXPECT_EQ(status_of(raw), 413) << raw.substr(0, 300);
  const json body = body_of(raw);
  EXPECT_EQ(body.value("instance", ""), "/v1/classify") << body.dump();
  const std::string id = body.value("request_id", "");
  EXPECT_EQ(id.size(), 32u) << body.dump();
  EXPECT_NE(raw.find("X-Request-ID: " + id + "\r\n"), std::string::npos) << raw.substr(0, 300);
  // The client's own id is kept.
  RawConnection conn2(d->port());
  ASSERT_TRUE(conn2.send_all("GET /livez HTTP/1.1\r\nHost: x\r\nX-Request-ID: mine-1\r\nContent-Length: 3\r\n\r\nabc"));
  const std::string raw2 = conn2.read_response();
  EXPECT_EQ(status_of(raw2), 400) << raw2.substr(0, 300);
  EXPECT_EQ(body_of(raw2).value("request_id", ""), "mine-1") << raw2.substr(0, 300);
  EXPECT_EQ(body_of(raw2).value("instance", ""), "/livez") << raw2.substr(0, 300);
  // A path that decodes to bytes that are not UTF-8 (%FF) is named with
  // U+FFFD in their place: writing it raw threw in the connection's thread,
  // which left the connection unanswered and open.
  RawConnection conn3(d->port());
  ASSERT_TRUE(conn3.send_all("GET /v1/verbs/%FF%C3 HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\n\r\nabc"));
  const std::string raw3 = conn3.read_response();
  EXPECT_EQ(status_of(raw3), 400) << raw3.substr(0, 300);
  EXPECT_EQ(body_of(raw3).value("instance", ""), "/v1/verbs/\xEF\xBF\xBD\xEF\xBF\xBD") << raw3.substr(0, 300);
  EXPECT_EQ(livez(*d, 5), 200);
}

TEST(Edge, FortyThousandHeaderLinesAreRefusedWithoutBeingRead) {
  auto d = start("edge-headers");
  ASSERT_TRUE(d);
  const double before = rss_mib(d->pid());
  // 40 000 header lines of 8 KB.
  const std::string line = "X-Filler: " + std::string(8000, 'b') + "\r\n";
  const auto f = flood(d->port(), "GET /livez HTTP/1.1\r\nHost: x\r\n", line, 40000 * line.size());
  EXPECT_EQ(status_of(f.answer), 431) << f.answer.substr(0, 200);
  EXPECT_EQ(body_of(f.answer).value("type", ""), "urn:verbd:problem:headers-too-large");
  EXPECT_LT(f.sent, std::size_t{64} << 20);
  EXPECT_LT(rss_mib(d->pid()), before + 64) << "before: " << before;
  // Many small header lines are counted too.
  const auto g = flood(d->port(), "GET /livez HTTP/1.1\r\n", "X-A: b\r\n", 40000 * 8);
  EXPECT_EQ(status_of(g.answer), 431) << g.answer.substr(0, 200);
  EXPECT_EQ(body_of(g.answer).value("type", ""), "urn:verbd:problem:too-many-headers");
  EXPECT_EQ(livez(*d, 5), 200);
}

TEST(Edge, RangeIsIgnoredEvenWithThousandsOfRanges) {
  const auto dir = temp_dir("edge-range");
  Daemon d(dir + "/verbd.db", {"--api-keys", write_key_file(dir, "write ops 0123456789abcdef-write\n")});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  auto whole = c->Get("/v1/openapi.json");
  ASSERT_TRUE(whole);
  ASSERT_EQ(whole->status, 200);
  std::string ranges = "bytes=";
  // Each `0-` is the whole document (the finding: 94 MB for 2 700 ranges).
  for (int i = 0; i < 2700; ++i) ranges += i ? ",0-" : "0-";
  auto r = c->Get("/v1/openapi.json", {{"Range", ranges}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body.size(), whole->body.size());
  auto one = c->Get("/v1/openapi.json", {{"Range", "bytes=0-9"}});
  ASSERT_TRUE(one);
  EXPECT_EQ(one->status, 200);
  EXPECT_EQ(one->body, whole->body);
}

TEST(Edge, ChunkedBodyOfAMethodWithoutBodyIsNotRead) {
  auto d = start("edge-pri");
  ASSERT_TRUE(d);
  const double before = rss_mib(d->pid());
  // `Chunked` capitalised, on PRI: 400 MiB of chunks.
  const std::string chunk = "10000\r\n" + std::string(0x10000, 'c') + "\r\n";
  for (const std::string method : {"PRI", "GET", "OPTIONS"}) {
    const auto f = flood(d->port(), method + " /v1/verbs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: Chunked\r\n\r\n",
                         chunk, std::size_t{400} << 20);
    EXPECT_EQ(status_of(f.answer), 400) << method << ": " << f.answer.substr(0, 300);
    EXPECT_LT(f.sent, std::size_t{64} << 20) << method;
  }
  EXPECT_LT(rss_mib(d->pid()), before + 64) << "before: " << before;
  EXPECT_EQ(livez(*d, 5), 200);
}

// A refused request whose body is a complete second request, sent on one
// connection: the second must not run.
std::string smuggled_create(const std::string& verb, const std::string& key) {
  const std::string body = json{{"name", verb}, {"roles", {"agent"}}}.dump();
  return "POST /v1/verbs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + key +
         "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

TEST(Edge, AnUnreadBodyIsNeverParsedAsTheNextRequest) {
  const auto dir = temp_dir("edge-smuggle");
  const std::string key = "0123456789abcdef-write";
  Daemon d(dir + "/verbd.db", {"--api-keys", write_key_file(dir, "write ops " + key + "\n"), "--max-body-bytes", "4096"});
  ASSERT_TRUE(d.start());
  const httplib::Headers auth{{"Authorization", "Bearer " + key}};
  {
    // 401: no key on the outer request.
    const auto inner = smuggled_create("smuggled401", key);
    RawConnection conn(d.port());
    ASSERT_TRUE(conn.send_all("POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
                              std::to_string(inner.size()) + "\r\n\r\n" + inner));
    const auto answer = conn.read_response(5000);
    EXPECT_EQ(status_of(answer), 401) << answer;
    EXPECT_NE(answer.find("Connection: close"), std::string::npos) << answer;
    // Nothing more comes on this connection: it is closed.
    const auto rest = conn.read_response(2000);
    EXPECT_EQ(rest.find("HTTP/1.1"), std::string::npos) << rest;
  }
  {
    // 413: the outer body is over --max-body-bytes.
    const auto inner = smuggled_create("smuggled413", key) + std::string(5000, ' ');
    RawConnection conn(d.port());
    ASSERT_TRUE(conn.send_all("POST /v1/verbs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + key +
                              "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(inner.size()) +
                              "\r\n\r\n" + inner));
    const auto answer = conn.read_response(5000);
    EXPECT_EQ(status_of(answer), 413) << answer;
    const auto rest = conn.read_response(2000);
    EXPECT_EQ(rest.find("HTTP/1.1"), std::string::npos) << rest;
  }
  auto c = d.client();
  EXPECT_EQ(get(*c, "/v1/verbs/smuggled401", auth).status, 404);
  EXPECT_EQ(get(*c, "/v1/verbs/smuggled413", auth).status, 404);
  // A request the daemon answers normally keeps its connection.
  RawConnection conn(d.port());
  ASSERT_TRUE(conn.send_all("GET /livez HTTP/1.1\r\nHost: x\r\n\r\nGET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
  std::string both;
  for (int i = 0; i < 50 && both.find("HTTP/1.1", both.find("HTTP/1.1") + 1) == std::string::npos; ++i) {
    both += conn.read_response(1000);
  }
  EXPECT_NE(both.find("HTTP/1.1", both.find("HTTP/1.1") + 1), std::string::npos) << both;
}

TEST(Edge, ConnectionsPastTheLimitGet503AtOnce) {
  // 2 threads for requests and 1 for event streams: 3 connections at most.
  auto d = start("edge-cap", {"--http-threads", "2", "--max-event-connections", "1"});
  ASSERT_TRUE(d);
  // Three connections that the server serves (their headers never end).
  // start()'s own connection leaves the count a moment after it closed:
  // while it is still counted one of the three is refused, and they are
  // opened again.
  std::vector<std::unique_ptr<RawConnection>> held;
  bool all_served = false;
  for (int attempt = 0; attempt < 30 && !all_served; ++attempt) {
    held.clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    for (int i = 0; i < 3; ++i) {
      held.push_back(std::make_unique<RawConnection>(d->port()));
      ASSERT_TRUE(held.back()->send_all("GET /livez HTTP/1.1\r\nHost: x\r\n"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    all_served = std::none_of(held.begin(), held.end(), [](const auto& h) { return h->readable(0); });
  }
  ASSERT_TRUE(all_served) << "three connections were never all served";
  // Refusals do not wait for each other: 30 silent connections past the
  // limit, then one more that asks.
  const auto t0 = Clock::now();
  std::vector<std::unique_ptr<RawConnection>> refused;
  for (int i = 0; i < 30; ++i) refused.push_back(std::make_unique<RawConnection>(d->port()));
  RawConnection extra(d->port());
  ASSERT_TRUE(extra.send_all("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
  const auto answer = extra.read_response(5000);
  EXPECT_EQ(status_of(answer), 503) << answer;
  EXPECT_NE(answer.find("Retry-After: "), std::string::npos) << answer;
  EXPECT_EQ(body_of(answer).value("type", ""), "urn:verbd:problem:too-many-connections");
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(3));
  held.clear();
  const auto t1 = Clock::now();
  int status = 0;
  while (status != 200 && Clock::now() - t1 < std::chrono::seconds(5)) status = livez(*d, 5);
  EXPECT_EQ(status, 200);
}

TEST(Edge, EventStreamsAtTheirLimitLeaveRoomForRequests) {
  auto d = start("edge-sse", {"--http-threads", "2", "--max-event-connections", "2"});
  ASSERT_TRUE(d);
  auto c = d->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  ASSERT_EQ(post(*c, waiting("/v1/verbs/go/demonstrations"),
                 {{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                  {"trace", {{"states", go_states("r2", "home", 2)}}}})
                .status,
            201);
  auto s = post(*c, "/v1/streams", {{"verbs", {"go"}}});
  ASSERT_EQ(s.status, 201) << s.body.dump();
  const std::string events = "/v1/streams/" + s.body["id"].get<std::string>() + "/events";
  // The set-up's kept-alive connection is closed: only the streams and the
  // requests below count against the 2 + 2 connections.
  c.reset();
  std::vector<std::unique_ptr<RawConnection>> streams;
  for (int i = 0; i < 2; ++i) {
    streams.push_back(std::make_unique<RawConnection>(d->port()));
    ASSERT_TRUE(streams.back()->send_all("GET " + events + " HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n"));
    ASSERT_TRUE(streams.back()->readable(5000));
  }
  // Both streams hold their threads; requests still have theirs. A closed
  // connection leaves the count a moment after the client closed it, so a
  // 503 too-many-connections is retried for a while: were the streams holding
  // request threads, every try would be refused.
  auto served = [&](const std::string& path) {
    int status = 0;
    for (int i = 0; i < 50 && status != 200; ++i) {
      if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (path == "/livez") {
        status = livez(*d, 5);
      } else {
        auto other = d->client();
        other->set_read_timeout(5, 0);
        status = get(*other, path).status;
      }
      if (status != 503) break;
    }
    return status;
  };
  EXPECT_EQ(served("/livez"), 200);
  EXPECT_EQ(served("/v1/verbs"), 200);
  EXPECT_EQ(served("/v1/verbs/go"), 200);
}

// Starts `d` with its stderr (the JSON log) going to `log_path`; the test's
// own stderr is restored before returning.
bool start_logged(Daemon& d, const std::string& log_path) {
  const int saved = dup(STDERR_FILENO);
  const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(fd, STDERR_FILENO);
  ::close(fd);
  const bool started = d.start();
  dup2(saved, STDERR_FILENO);
  ::close(saved);
  return started;
}

// The JSON log records with this "msg".
std::vector<json> log_records(const std::string& log_path, const std::string& msg) {
  std::ifstream in(log_path);
  std::vector<json> out;
  for (std::string line; std::getline(in, line);) {
    auto j = json::parse(line, nullptr, false);
    if (j.is_object() && j.value("msg", "") == msg) out.push_back(j);
  }
  return out;
}

// The value of a counter line `name{labels} N` in a /metrics text, -1 when absent.
long counter(const std::string& metrics, const std::string& series) {
  const auto at = metrics.find("\n" + series + " ");
  if (at == std::string::npos) return -1;
  return std::stol(metrics.substr(at + series.size() + 2));
}

TEST(Edge, EveryTransportRefusalIsLoggedAndCounted) {
  // 4 + 1 connections; a request must arrive within 3 s (time for the sixth
  // connection below to be refused while the five are held, on a slow
  // machine too); bodies of 4 KiB.
  const auto dir = temp_dir("edge-refusals");
  const std::string log = dir + "/verbd.log";
  Daemon d(dir + "/verbd.db", {"--http-threads", "4", "--max-event-connections", "1", "--request-timeout-seconds",
                               "3", "--max-body-bytes", "4096"});
  ASSERT_TRUE(start_logged(d, log));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // start()'s own connection has ended
  // The connection cap first: five held connections, the sixth is refused.
  {
    std::vector<std::unique_ptr<RawConnection>> held;
    for (int i = 0; i < 5; ++i) {
      held.push_back(std::make_unique<RawConnection>(d.port()));
      ASSERT_TRUE(held.back()->send_all("GET /livez HTTP/1.1\r\nHost: x\r\n"));  // headers never end: 408 later
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    RawConnection extra(d.port());
    EXPECT_EQ(status_of(extra.read_response(5000)), 503);
    for (auto& h : held) EXPECT_EQ(status_of(h->read_response(10000)), 408);
  }
  const std::map<std::string, std::pair<int, std::string>> provoke = {
      {"request-line-too-long", {414, "GET /" + std::string(9000, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n"}},
      {"headers-too-large", {431, "GET /livez HTTP/1.1\r\nX-Big: " + std::string(70000, 'b') + "\r\n\r\n"}},
      {"too-many-headers", {431, [] {
         std::string r = "GET /livez HTTP/1.1\r\n";
         for (int i = 0; i < 200; ++i) r += "X-H" + std::to_string(i) + ": v\r\n";
         return r + "\r\n";
       }()}},
      {"body-not-allowed", {400, "GET /livez HTTP/1.1\r\nX-Request-ID: with-body\r\nContent-Length: 3\r\n\r\nabc"}},
      {"invalid-content-length", {400, "POST /v1/verbs HTTP/1.1\r\nContent-Length: -3\r\n\r\nabc"}},
      {"conflicting-framing",
       {400, "POST /v1/verbs HTTP/1.1\r\nContent-Length: 3\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n"}},
      {"body-too-large", {413, "POST /v1/verbs HTTP/1.1\r\nContent-Length: 5000\r\n\r\n{}"}},
  };
  // A held connection's slot is given back just after its socket closes: on a
  // loaded machine the next connection may still find every slot taken. Such
  // a 503 is a refusal too (counted and logged as one); the request is sent
  // again once a slot is free.
  int late_slots = 0;
  for (const auto& [reason, p] : provoke) {
    std::string answer;
    for (;;) {
      RawConnection conn(d.port());
      conn.send_all(p.second);
      answer = conn.read_response(5000);
      if (status_of(answer) != 503 || body_of(answer).value("type", "") != "urn:verbd:problem:too-many-connections" ||
          late_slots >= 100) {
        break;
      }
      ++late_slots;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(status_of(answer), p.first) << reason << ": " << answer.substr(0, 300);
    EXPECT_EQ(body_of(answer).value("type", ""), "urn:verbd:problem:" + reason) << answer.substr(0, 300);
  }
  auto c = d.client();
  auto m = c->Get("/metrics");
  ASSERT_TRUE(m);
  std::map<std::string, int> want = {{"too-many-connections", 1 + late_slots}, {"request-timeout", 5}};
  for (const auto& [reason, p] : provoke) want[reason] = 1;
  for (const auto& [reason, n] : want) {
    EXPECT_EQ(counter(m->body, "verbd_http_refusals_total{reason=\"" + reason + "\"}"), n) << reason << "\n" << m->body;
  }
  EXPECT_EQ(counter(m->body, "verbd_http_refusals_total{reason=\"other\"}"), 0);
  // One log record per refusal, with status, reason and the client's address.
  d.terminate();
  std::map<std::string, int> logged;
  for (const auto& r : log_records(log, "request refused")) {
    ++logged[r.value("reason", "")];
    EXPECT_EQ(r.value("remote", ""), "127.0.0.1") << r.dump();
    EXPECT_EQ(r.value("level", ""), "warning") << r.dump();
    const std::string reason = r.value("reason", "");
    const int status = reason == "too-many-connections" ? 503 : reason == "request-timeout" ? 408
                                                                  : provoke.at(reason).first;
    EXPECT_EQ(r.value("status", 0), status) << r.dump();
    if (reason == "body-not-allowed") {
      EXPECT_EQ(r.value("request_id", ""), "with-body") << r.dump();
      EXPECT_EQ(r.value("path", ""), "/livez") << r.dump();
    }
  }
  EXPECT_EQ(logged, want);
}

// A demonstration upload of about `bytes` bytes of JSON.
std::string large_demonstration(std::size_t bytes) {
  int n = 1;
  std::string body;
  do {
    n *= 2;
    body = json{{"label", "success"}, {"binding", {{"agent", "r2"}, {"place", "home"}}},
                {"trace", {{"states", go_states("r2", "home", n)}}}}.dump();
  } while (body.size() < bytes);
  return body;
}

TEST(Edge, UploadsPastTheMemoryBudgetGet503WhileTheBudgetIsHeldAndTheRestSucceed) {
  // The finding: the budget was reserved after the body was read, so the
  // bodies of slow uploads were held unreserved. Each upload here reserves
  // 40 x ~100 KB = ~4.4 MB of a 10 MB budget from its Content-Length, before
  // its first body byte: two slow uploads hold it while four more arrive.
  auto d = start("edge-budget", {"--memory-budget", "10000000"});
  ASSERT_TRUE(d);
  auto c = d->client();
  ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  const std::string body = large_demonstration(100'000);
  ASSERT_LT(body.size() * 40 * 2, 10'000'000u);
  ASSERT_GT(body.size() * 40 * 3, 10'000'000u);
  const std::string head = "POST /v1/verbs/go/demonstrations HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                           "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n";
  std::vector<std::unique_ptr<RawConnection>> slow(2);
  auto start_slow = [&](std::unique_ptr<RawConnection>& s) {
    s = std::make_unique<RawConnection>(d->port());
    return s->send_all(head + body.substr(0, body.size() / 2));
  };
  for (auto& s : slow) ASSERT_TRUE(start_slow(s));
  // Until both slow uploads were taken up and hold their reservations, an
  // upload may still fit: probed (each one that fits is counted) until one
  // is refused. A slow upload whose headers arrived while a probe held its
  // share was refused at once (answered before its body): it starts again.
  int created = 0;
  for (int probe = 0;; ++probe) {
    for (auto& s : slow) {
      if (s->readable(0)) {
        ASSERT_TRUE(start_slow(s));
      }
    }
    auto p = post_raw(*c, "/v1/verbs/go/demonstrations", body, "application/json");
    if (p.status == 503) break;
    ASSERT_EQ(p.status, 201) << p.body.dump();
    ASSERT_LT(probe, 100) << "the slow uploads never held the budget";
    ++created;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::vector<std::thread> uploads;
  std::vector<int> statuses(4, 0);
  std::vector<std::string> retry_after(4);
  for (int i = 0; i < 4; ++i) {
    uploads.emplace_back([&, i] {
      auto own = d->client();
      auto r = own->Post("/v1/verbs/go/demonstrations", body, "application/json");
      if (!r) return;
      statuses[i] = r->status;
      retry_after[i] = r->get_header_value("Retry-After");
      if (r->status == 503) {
        EXPECT_EQ(json::parse(r->body, nullptr, false).value("type", ""), "urn:verbd:problem:memory-budget") << r->body;
      }
    });
  }
  for (auto& t : uploads) t.join();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(statuses[i], 503) << i;
    EXPECT_FALSE(retry_after[i].empty()) << i;
  }
  for (auto& s : slow) {
    ASSERT_TRUE(s->send_all(body.substr(body.size() / 2)));
    const auto answer = s->read_response(10000);
    EXPECT_EQ(status_of(answer), 201) << answer.substr(0, 300);
    created += status_of(answer) == 201;
  }
  // Given back: the next upload fits again.
  auto after = post_raw(*c, waiting("/v1/verbs/go/demonstrations"), body, "application/json");
  EXPECT_EQ(after.status, 201) << after.body.dump();
  created += after.status == 201;
  // Nothing lost or half-applied: exactly the acknowledged uploads are stored.
  auto list = get(*c, "/v1/verbs/go/demonstrations?page_size=100");
  ASSERT_EQ(list.status, 200);
  EXPECT_EQ(list.body["demonstrations"].size(), static_cast<std::size_t>(created)) << list.body.dump().substr(0, 300);
}

TEST(Edge, AChunkedUploadGrowsItsReservationAsItIsRead) {
  // No Content-Length to reserve by: 300 KB chunked would hold 12 MB, more
  // than the whole 10 MB budget, and is refused on its way in.
  auto d = start("edge-budget-chunked", {"--memory-budget", "10000000"});
  ASSERT_TRUE(d);
  std::string chunked;
  const std::string chunk(0x4000, ' ');
  for (int i = 0; i < 20; ++i) chunked += "4000\r\n" + chunk + "\r\n";
  const auto f = flood(d->port(), "POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                  "Transfer-Encoding: chunked\r\n\r\n",
                       chunked, chunked.size());
  EXPECT_EQ(status_of(f.answer), 413) << f.answer.substr(0, 300);
  EXPECT_EQ(body_of(f.answer).value("type", ""), "urn:verbd:problem:memory-budget") << f.answer.substr(0, 300);
  auto c = d->client();
  EXPECT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent"}}}).status, 201);
}

TEST(Edge, TheDaemonsSocketsAreCloseOnExec) {
  auto d = start("edge-cloexec");
  ASSERT_TRUE(d);
  RawConnection open(d->port());
  ASSERT_TRUE(open.send_all("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
  ASSERT_FALSE(open.read_response(5000).empty());  // accepted and served; still open
  const std::string proc = "/proc/" + std::to_string(d->pid());
  int sockets = 0;
  for (const auto& fd : std::filesystem::directory_iterator(proc + "/fd")) {
    std::error_code ec;
    const auto target = std::filesystem::read_symlink(fd.path(), ec).string();
    if (ec || target.rfind("socket:", 0) != 0) continue;
    ++sockets;
    std::ifstream info(proc + "/fdinfo/" + fd.path().filename().string());
    std::string key, flags;
    while (info >> key >> flags && key != "flags:") {
    }
    // O_CLOEXEC is 02000000 in the octal flags.
    EXPECT_NE(std::stoul(flags, nullptr, 8) & 02000000, 0u) << "fd " << fd.path().filename() << " flags " << flags;
  }
  EXPECT_GE(sockets, 2);  // the listening socket and the open connection
}

}  // namespace
}  // namespace verbd::testing
