// Every bad input the issue lists gets a 4xx application/problem+json naming
// the field, and the server keeps serving afterwards (checked after each test).
#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>

#include "shared_daemon.h"

namespace verbd::testing {
namespace {

class BadInputTest : public SharedDaemonTest<BadInputTest> {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(start_daemon("bad"));
    auto c = daemon_->client();
    ASSERT_EQ(post(*c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  }
  void TearDown() override {
    SharedDaemonTest::TearDown();
    auto c = daemon_->client();
    EXPECT_EQ(get(*c, "/v1/verbs/go").status, 200);
  }
  static Answer upload(const json& body) {
    auto c = daemon_->client();
    return post(*c, "/v1/verbs/go/demonstrations", body);
  }
};

const json kGood{{"states", {{"A(r,h)"}, {"B(r,h)"}}}};

TEST_F(BadInputTest, MalformedJson) {
  auto c = daemon_->client();
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations", "{\"trace\": [1, 2", "application/json"), 400);
  expect_problem(post_raw(*c, "/v1/verbs", "", "application/json"), 400);
  expect_problem(post_raw(*c, "/v1/classify", "{\"trace\": \"\xff\xfe\"}", "application/json"), 400);
  expect_problem(post_raw(*c, "/v1/verbs", std::string(100000, '[') + std::string(100000, ']'), "application/json"), 400);
}

// Invalid UTF-8 used to reach the store's strict JSON writer, whose
// exception ended the writer thread and the process (issue #17, finding 1).
TEST_F(BadInputTest, InvalidUtf8IsRefusedAtTheEdgeAndTheServerGoesOn) {
  auto c = daemon_->client();
  expect_problem(post_raw(*c, "/v1/verbs/go:import", "(e1 ((\"A\xff(x)\" 0 1)))", "text/plain"), 400, "body");
  expect_problem(post_raw(*c, "/v1/verbs/go:import?binding=agent:%FF", "(e1 ((\"A(x)\" 0 1)))", "text/plain"), 400,
                 "binding");
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations?label=succ%C0%80ess", kGood.dump(), "application/json"), 400,
                 "label");
  EXPECT_EQ(get(*c, "/livez").status, 200);
  // The same import with valid text (a multi-byte name) is stored.
  auto ok = post_raw(*c, "/v1/verbs/go:import?binding=agent:x", "(e1 ((\"Über(x)\" 0 1)))", "text/plain");
  EXPECT_EQ(ok.status, 201) << ok.body.dump();
}

TEST_F(BadInputTest, WrongTypes) {
  auto c = daemon_->client();
  expect_problem(post(*c, "/v1/verbs", {{"name", 5}}), 422, "name");
  expect_problem(post(*c, "/v1/verbs", {{"name", "x"}, {"roles", "agent"}}), 422, "roles");
  expect_problem(post(*c, "/v1/verbs", {{"name", "x"}, {"roles", {"a", "a"}}}), 422, "roles[1]");
  expect_problem(post(*c, "/v1/verbs", json::array()), 422);
  expect_problem(upload({{"trace", {{"states", "x"}}}}), 422, "trace.states");
  expect_problem(upload({{"trace", {{"states", {{1, 2}}}}}}), 422, "trace.states[0][0]");
  expect_problem(upload({{"trace", kGood}, {"label", 3}}), 422, "label");
  expect_problem(upload({{"trace", kGood}, {"label", "great"}}), 422, "label");
  expect_problem(upload({{"trace", kGood}, {"source", "alien"}}), 422, "source");
  expect_problem(upload({{"trace", kGood}, {"binding", {{"agent", 7}}}}), 422, "binding.agent");
  expect_problem(upload({{"trace", kGood}, {"colour", "red"}}), 422, "colour");
  expect_problem(upload({{"trace", {{"fluents", {{{"p", "A"}, {"start", "0"}, {"end", 1}}}}}}}), 422, "trace.fluents[0].start");
  expect_problem(upload({{"trace", {{"tracks", json::array()}}}}), 422, "trace.tracks");
  expect_problem(upload({{"trace", {{"frames", json::array()}}}}), 422, "trace");
  expect_problem(upload({{"trace", {{"states", {{"A"}}}, {"fluents", json::array()}}}}), 422, "trace");
  expect_problem(upload({{"label", "success"}}), 422, "trace");
  expect_problem(put(*c, "/v1/demonstrations/1/label", {{"label", 1}}), 422, "label");
  expect_problem(post(*c, "/v1/classify", {{"trace", kGood}, {"k", -1}}), 422, "k");
}

TEST_F(BadInputTest, UnknownVerbAndDemonstration) {
  auto c = daemon_->client();
  expect_problem(post(*c, "/v1/verbs/nope/demonstrations", {{"trace", kGood}}), 404);
  expect_problem(get(*c, "/v1/verbs/nope/model"), 404);
  expect_problem(get(*c, "/v1/demonstrations/999999"), 404);
  expect_problem(put(*c, "/v1/demonstrations/999999/label", {{"label", "success"}}), 404);
  expect_problem(post_raw(*c, "/v1/verbs/nope:import", "(0 ((\"A(x)\" 0 1)))", "text/plain"), 404);
  expect_problem(get(*c, "/v1/verbs/go/model?kind=fsm"), 422, "kind");
  // A verb of its own: other tests of this shared daemon label demonstrations of go.
  const int created = post(*c, "/v1/verbs", {{"name", "unlabelled"}, {"roles", {"agent"}}}).status;
  ASSERT_TRUE(created == 201 || created == 409) << created;  // 409: a repeated run
  expect_problem(get(*c, "/v1/verbs/unlabelled/model?kind=vfsm"), 404, "kind");  // no labelled demonstration
}

TEST_F(BadInputTest, BindingNamesAnUnknownRole) {
  expect_problem(upload({{"trace", kGood}, {"binding", {{"pilot", "r2"}}}}), 422, "binding.pilot");
  expect_problem(upload({{"trace", kGood}, {"binding", {{"agent", "r2"}, {"place", "r2"}}}}), 422, "binding");
}

TEST_F(BadInputTest, TraceWithZeroSteps) {
  expect_problem(upload({{"trace", {{"states", json::array()}}}}), 422, "trace.states");
  expect_problem(upload({{"trace", {{"fluents", json::array()}}}}), 422, "trace.fluents");
}

TEST_F(BadInputTest, FluentEndsBeforeItStarts) {
  expect_problem(upload({{"trace", {{"fluents", {{{"p", "A(r,h)"}, {"start", 5}, {"end", 2}}}}}}}), 422,
                 "trace.fluents[0].end");
  expect_problem(upload({{"trace", {{"fluents", {{{"p", "A(r,h)"}, {"start", -1}, {"end", 2}}}}}}}), 422,
                 "trace.fluents[0].start");
  expect_problem(upload({{"trace", {{"fluents", {{{"p", "A(r,h)"}, {"start", 0}, {"end", 9}}}}, {"length", 3}}}}), 422,
                 "trace.length");
}

TEST_F(BadInputTest, PropositionOfOneMegabyte) {
  const std::string huge = "Big(" + std::string(1 << 20, 'x') + ")";
  expect_problem(upload({{"trace", {{"states", {{huge}}}}}}), 422, "trace.states[0][0]");
  expect_problem(upload({{"trace", {{"fluents", {{{"p", huge}, {"start", 0}, {"end", 1}}}}}}}), 422, "trace.fluents[0].p");
}

TEST_F(BadInputTest, OneGibibyteChunkedBodyIsCutOff) {
  RawConnection conn(daemon_->port());
  ASSERT_TRUE(conn.connected());
  ASSERT_TRUE(conn.send_all("POST /v1/verbs/go/demonstrations HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                            "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"));
  const std::string chunk = "100000\r\n" + std::string(1 << 20, ' ') + "\r\n";  // 1 MiB of JSON whitespace
  int sent = 0;
  for (; sent < 1024; ++sent) {  // up to 1 GiB
    if (conn.readable(0) || !conn.send_all(chunk)) break;
  }
  const std::string raw = conn.read_response();
  EXPECT_EQ(status_of(raw), 413) << raw.substr(0, 300);
  EXPECT_LT(sent, 64) << "the server read far beyond the 16 MiB limit";
  EXPECT_NE(raw.find("application/problem+json"), std::string::npos);
}

TEST_F(BadInputTest, OversizedContentLengthIsRefusedBeforeReading) {
  RawConnection conn(daemon_->port());
  ASSERT_TRUE(conn.connected());
  ASSERT_TRUE(conn.send_all("POST /v1/verbs/go/demonstrations HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                            "Content-Length: 1073741824\r\n\r\n{"));
  const std::string raw = conn.read_response();
  EXPECT_EQ(status_of(raw), 413) << raw.substr(0, 300);
  EXPECT_EQ(body_of(raw).value("status", 0), 413);
}

std::string gzip_of_zeros(std::size_t bytes) {
  z_stream z{};
  deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY);
  const std::string zeros(1 << 20, ' ');
  std::string out;
  char buf[1 << 16];
  for (std::size_t done = 0; done < bytes; done += zeros.size()) {
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(zeros.data()));
    z.avail_in = static_cast<uInt>(zeros.size());
    const int flush = done + zeros.size() >= bytes ? Z_FINISH : Z_NO_FLUSH;
    do {
      z.next_out = reinterpret_cast<Bytef*>(buf);
      z.avail_out = sizeof buf;
      deflate(&z, flush);
      out.append(buf, sizeof buf - z.avail_out);
    } while (z.avail_out == 0);
  }
  deflateEnd(&z);
  return out;
}

TEST_F(BadInputTest, GzipBombIsCutOffAfterDecompression) {
  static const std::string bomb = gzip_of_zeros(std::size_t{1} << 30);  // 1 GiB of spaces, ~1 MiB gzipped
  ASSERT_LT(bomb.size(), std::size_t{4} << 20);
  auto c = daemon_->client();
  auto a = post_raw(*c, "/v1/verbs/go/demonstrations", bomb, "application/json", {{"Content-Encoding", "gzip"}});
  expect_problem(a, 413);
  // A small gzipped body is accepted: compression itself is fine.
  const std::string small = json{{"trace", kGood}}.dump();
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::string gz(1024, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(small.data()));
  z.avail_in = static_cast<uInt>(small.size());
  z.next_out = reinterpret_cast<Bytef*>(gz.data());
  z.avail_out = static_cast<uInt>(gz.size());
  deflate(&z, Z_FINISH);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  auto c2 = daemon_->client();
  EXPECT_EQ(post_raw(*c2, "/v1/verbs/go/demonstrations", gz, "application/json", {{"Content-Encoding", "gzip"}}).status, 201);
  auto c3 = daemon_->client();
  expect_problem(post_raw(*c3, "/v1/verbs/go/demonstrations", "xx", "application/json", {{"Content-Encoding", "gzip"}}), 400);
}

TEST_F(BadInputTest, ACodingTheServerCannotDecodeIs415NotReadAsText) {
  // cpp-httplib decodes gzip, deflate and br; any other coding it would pass
  // on undecoded. A stacked or upper-case coding too, and two headers.
  const std::string body = json{{"trace", kGood}}.dump();
  for (const httplib::Headers& h : std::vector<httplib::Headers>{{{"Content-Encoding", "zstd"}},
                                                                  {{"Content-Encoding", "gzip, gzip"}},
                                                                  {{"Content-Encoding", "GZIP"}},
                                                                  {{"Content-Encoding", "gzip"}, {"Content-Encoding", "gzip"}}}) {
    auto c = daemon_->client();
    auto a = post_raw(*c, "/v1/verbs/go/demonstrations", body, "application/json", h);
    expect_problem(a, 415);
    EXPECT_EQ(a.body.value("field", std::string()), "Content-Encoding") << a.body.dump();
  }
  auto c = daemon_->client();
  EXPECT_EQ(post_raw(*c, "/v1/verbs/go/demonstrations", body, "application/json", {{"Content-Encoding", "identity"}}).status,
            201);
}

TEST_F(BadInputTest, AQueryParameterGivenTwiceIs400) {
  auto c = daemon_->client();
  auto a = get(*c, "/v1/verbs?page_size=1&page_size=500");
  expect_problem(a, 400);
  EXPECT_EQ(a.body.value("field", std::string()), "page_size") << a.body.dump();
  EXPECT_EQ(get(*c, "/v1/verbs?page_size=1").status, 200);
}

TEST_F(BadInputTest, BodiesWhereNoneBelong) {
  RawConnection conn(daemon_->port());
  ASSERT_TRUE(conn.send_all("GET /v1/verbs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n"));
  EXPECT_EQ(status_of(conn.read_response()), 400);
  RawConnection conn2(daemon_->port());
  ASSERT_TRUE(conn2.send_all("POST /v1/nowhere HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n"));
  const std::string raw = conn2.read_response();
  EXPECT_EQ(status_of(raw), 404);
  EXPECT_EQ(body_of(raw).value("status", 0), 404);
}

TEST_F(BadInputTest, WrongMediaTypesAndBrokenImports) {
  auto c = daemon_->client();
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations", "<xml/>", "application/xml"), 415);
  expect_problem(post_raw(*c, "/v1/verbs/go:import", "{}", "application/json"), 415);
  expect_problem(post_raw(*c, "/v1/verbs/go:import", "(0 ((\"A(x)\" 0 ", "text/plain"), 422, "body");
  EXPECT_EQ(post_raw(*c, "/v1/verbs/go:import", "(0 ((\"A(x)\" 0 1)))", "text/plain").status, 201);
  expect_problem(post_raw(*c, "/v1/verbs/go:import?label=maybe", "(0 ((\"A(x)\" 0 1)))", "text/plain"), 422, "label");
  expect_problem(post_raw(*c, "/v1/verbs/go:import?binding=pilot:x", "(0 ((\"A(x)\" 0 1)))", "text/plain"), 422,
                 "binding.pilot");
}

TEST_F(BadInputTest, NdjsonErrorsNameTheLine) {
  auto c = daemon_->client();
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations", "{\"format\":\"states\"}\n[\"A(x)\"]\n[oops\n",
                          "application/x-ndjson"), 400);
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations", "[\"A(x)\"]\n", "application/x-ndjson"), 422, "line 1");
  expect_problem(post_raw(*c, "/v1/verbs/go/demonstrations", "{\"format\":\"states\"}\n", "application/x-ndjson"), 422,
                 "trace.states");
}

}  // namespace
}  // namespace verbd::testing
