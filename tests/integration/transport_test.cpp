// The transport is the one place a body's framing is checked (issue #17): a
// request whose body is refused for its framing (a body on a method without
// one, a malformed or doubled Content-Length, Content-Length together with
// Transfer-Encoding, a length past --max-body-bytes) is answered by
// server::GuardedServer itself and never reaches a route, and every such
// refusal is reported to the refusal sink: logged and counted by the Api.
// In process: one end of a socketpair served by GuardedServer::serve_connection
// (the entry point the HTTP fuzz harness uses), the Api on a real store (a
// SQLite file, or a fresh PostgreSQL database in the PostgreSQL variant).
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "api/api.h"
#include "daemon.h"
#include "fuzz/http_fixture.h"
#include "http_util.h"
#include "server/http_server.h"
#include "storage/open_store.h"

namespace verbd::testing {
namespace {

class TransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir("transport");
    auto s = storage::open_store(fresh_pg_database("transport").value_or(dir_ + "/t.db"), {});
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(s).value();
    api::ApiOptions options;
    options.max_body_bytes = 4096;
    options.log = [this](api::LogLevel, const json& record) {
      std::lock_guard lock(mu_);
      log_.push_back(record);
    };
    api_ = std::make_unique<api::Api>(*store_, std::move(options));
    server::EdgeLimits limits;
    limits.max_body_bytes = 4096;
    server_ = std::make_unique<server::GuardedServer>(limits);
    server_->set_refusal_sink([this](const api::Refusal& r) { api_->record_refusal(r); });
    api_->install(*server_);
    ASSERT_EQ(status_of(send(post("/v1/verbs", R"({"name": "go", "roles": ["agent"]})"))), 201);
  }
  void TearDown() override {
    server_.reset();
    api_.reset();
    store_.reset();
    std::filesystem::remove_all(dir_);
  }

  std::string send(const std::string& raw) { return fuzz::serve_input(*server_, raw); }
  static std::string post(const std::string& path, const std::string& body, const std::string& extra = "") {
    return "POST " + path + " HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" + extra +
           "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  }
  std::vector<json> refusals() {
    std::lock_guard lock(mu_);
    std::vector<json> out;
    for (const auto& r : log_) {
      if (r.value("msg", "") == "request refused") out.push_back(r);
    }
    return out;
  }

  std::string dir_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<api::Api> api_;
  std::unique_ptr<server::GuardedServer> server_;
  std::mutex mu_;
  std::vector<json> log_;
};

TEST_F(TransportTest, ARefusedFramingIsAnsweredByTheTransportAndNeverRouted) {
  struct Case {
    std::string raw;
    int status;
    std::string type;
  };
  const std::string inner = post("/v1/verbs", R"({"name": "smuggled", "roles": ["agent"]})");
  const std::vector<Case> cases = {
      // A DELETE route runs without reading a body: a body on it must stop it.
      {"DELETE /v1/verbs/go HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\n\r\n{}", 400, "body-not-allowed"},
      {"DELETE /v1/verbs/go HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 400,
       "body-not-allowed"},
      {"GET /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Length: " + std::to_string(inner.size()) + "\r\n\r\n" + inner,
       400, "body-not-allowed"},
      {"POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Length: 1x\r\n\r\n" + inner, 400, "invalid-content-length"},
      {"POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n{}" + inner, 400,
       "invalid-content-length"},
      {"POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n" +
           inner,
       400, "conflicting-framing"},
      {"POST /v1/verbs HTTP/1.1\r\nHost: x\r\nX-Request-ID: big-one\r\nContent-Length: 5000\r\n\r\n" + inner, 413,
       "body-too-large"},
  };
  for (const auto& c : cases) {
    const auto answer = send(c.raw);
    EXPECT_EQ(status_of(answer), c.status) << c.raw.substr(0, 80) << "\n" << answer;
    EXPECT_EQ(body_of(answer).value("type", ""), "urn:verbd:problem:" + c.type) << answer;
    EXPECT_NE(answer.find("Connection: close"), std::string::npos) << answer;
    // Exactly one response: what followed the head was never parsed as a request.
    EXPECT_EQ(answer.find("HTTP/1.1", 1), std::string::npos) << answer;
  }
  EXPECT_EQ(status_of(send("GET /v1/verbs/go HTTP/1.1\r\nHost: x\r\n\r\n")), 200);
  EXPECT_EQ(status_of(send("GET /v1/verbs/smuggled HTTP/1.1\r\nHost: x\r\n\r\n")), 404);

  // One log record per refusal, none from the request log: no route ran.
  const auto logged = refusals();
  ASSERT_EQ(logged.size(), cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(logged[i]["reason"], cases[i].type) << logged[i].dump();
    EXPECT_EQ(logged[i]["status"], cases[i].status) << logged[i].dump();
    EXPECT_TRUE(logged[i].contains("method")) << logged[i].dump();
    EXPECT_TRUE(logged[i].contains("remote")) << logged[i].dump();
  }
  EXPECT_EQ(logged.back().value("request_id", ""), "big-one");
  const auto metrics = send("GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_NE(metrics.find("verbd_http_refusals_total{reason=\"body-not-allowed\"} 3"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("verbd_http_refusals_total{reason=\"invalid-content-length\"} 2"), std::string::npos);
  EXPECT_NE(metrics.find("verbd_http_refusals_total{reason=\"conflicting-framing\"} 1"), std::string::npos);
  EXPECT_NE(metrics.find("verbd_http_refusals_total{reason=\"body-too-large\"} 1"), std::string::npos);
  EXPECT_NE(metrics.find("verbd_http_refusals_total{reason=\"request-timeout\"} 0"), std::string::npos);
}

TEST_F(TransportTest, AnAdmittedBodyIsServedAndTheConnectionKeptAlive) {
  const auto answer = send(post("/v1/verbs", R"({"name": "come", "roles": ["agent"]})") +
                           "GET /v1/verbs/come HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(status_of(answer), 201) << answer;
  const auto second = answer.find("HTTP/1.1", 1);
  ASSERT_NE(second, std::string::npos) << answer;
  EXPECT_EQ(status_of(answer.substr(second)), 200) << answer;
  EXPECT_TRUE(refusals().empty());
}

}  // namespace
}  // namespace verbd::testing
