// deploy/nginx/verbd.conf in front of a real verbd (issue #17, findings 3
// and 4 at the edge): nginx from Debian runs as a subprocess with the
// shipped file (only its listen address and upstream rewritten) on a free
// loopback port, and the hostile requests of the findings are replayed
// through it. The daemon must stay healthy and every answer bounded.
// Skips when /usr/sbin/nginx is not installed.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>

#include <atomic>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "integration/daemon.h"
#include "integration/http_util.h"

namespace verbd::testing {
namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kNginx = "/usr/sbin/nginx";

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  int port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  close(fd);
  return port;
}


std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "deploy/nginx/verbd.conf no longer has '" << from << "'";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// nginx in the foreground, one process, everything in its own folder.
class Nginx {
 public:
  Nginx(const std::string& dir, int upstream_port) : dir_(dir), upstream_port_(upstream_port) {}
  Nginx(const Nginx&) = delete;
  Nginx& operator=(const Nginx&) = delete;
  ~Nginx() { stop(); }

  // A free port is closed before nginx binds it, so another process (any
  // test's outgoing connection) may take it meanwhile: then nginx cannot
  // bind (or the probe reaches that other process) and it starts again on
  // another port.
  bool start() {
    for (int attempt = 0; attempt < 5; ++attempt) {
      port_ = free_port();
      write_conf();
      if (run()) return true;
      stop();
      if (error_log().find("bind()") == std::string::npos) return false;  // not the port: a real failure
    }
    return false;
  }

  int port() const { return port_; }
  std::string error_log() const {
    std::ifstream in(dir_ + "/error.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::unique_ptr<httplib::Client> client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_read_timeout(10, 0);
    c->set_connection_timeout(5, 0);
    return c;
  }

 private:
  void write_conf() const {
    std::ifstream shipped(std::string(VERBD_SOURCE_DIR) + "/deploy/nginx/verbd.conf");
    std::stringstream site;
    site << shipped.rdbuf();
    std::string conf = site.str();
    conf = replace_once(conf, "listen 80;", "listen 127.0.0.1:" + std::to_string(port_) + ";");
    conf = replace_once(conf, "server 127.0.0.1:8080;", "server 127.0.0.1:" + std::to_string(upstream_port_) + ";");
    std::ofstream out(dir_ + "/nginx.conf");
    // CI runs as root: with master_process off nginx stays the invoking user.
    out << "daemon off;\nmaster_process off;\nworker_processes 1;\npid " << dir_ << "/nginx.pid;\n"
        << "error_log " << dir_ << "/error.log warn;\nevents { worker_connections 512; }\nhttp {\n"
        << "  access_log " << dir_ << "/access.log;\n";
    for (const char* t : {"client_body", "proxy", "fastcgi", "uwsgi", "scgi"}) {
      out << "  " << t << "_temp_path " << dir_ << "/" << t << ";\n";
    }
    out << conf << "\n}\n";
  }

  // Starts nginx on port_: true once nginx wrote its pid file (it does so
  // after it bound its port), the port answers and no bind failed.
  bool run() {
    std::filesystem::remove(dir_ + "/error.log");
    std::filesystem::remove(dir_ + "/nginx.pid");
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      execl(kNginx, kNginx, "-p", dir_.c_str(), "-c", (dir_ + "/nginx.conf").c_str(), nullptr);
      _exit(127);
    }
    for (int i = 0; i < 500; ++i) {
      if (std::filesystem::exists(dir_ + "/nginx.pid")) {
        RawConnection probe(port_);
        if (probe.connected()) return error_log().find("bind()") == std::string::npos;
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  void stop() { kill_and_reap(pid_); }

  std::string dir_;
  int upstream_port_;
  int port_ = 0;
  pid_t pid_ = -1;
};


// nginx's own refusals are problem+json as verbd's are: the content type,
// and a body with verbd's fields whose status is the status line's.
void expect_problem_answer(const std::string& raw, const std::string& what) {
  const auto head_end = raw.find("\r\n\r\n");
  ASSERT_NE(head_end, std::string::npos) << what << ": no answer: " << raw.substr(0, 200);
  std::string head = raw.substr(0, head_end);
  for (auto& ch : head) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  EXPECT_NE(head.find("\r\ncontent-type: application/problem+json"), std::string::npos) << what << ": " << raw.substr(0, 400);
  const json body = body_of(raw);
  ASSERT_TRUE(body.is_object()) << what << ": " << raw.substr(0, 400);
  EXPECT_EQ(body.value("status", 0), status_of(raw)) << what << ": " << body.dump();
  EXPECT_EQ(body.value("type", std::string()).rfind("urn:verbd:problem:", 0), 0u) << what << ": " << body.dump();
  EXPECT_TRUE(body["title"].is_string() && body["detail"].is_string()) << what << ": " << body.dump();
}

class ProxyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (access(kNginx, X_OK) != 0) GTEST_SKIP() << kNginx << " is not installed (apt-get install nginx)";
    dir_ = temp_dir("proxy");
    daemon_ = std::make_unique<Daemon>(dir_ + "/verbd.db",
                                       std::vector<std::string>{"--api-keys", write_key_file(dir_, "write ops " + key_ + "\n")});
    ASSERT_TRUE(daemon_->start());
    nginx_ = std::make_unique<Nginx>(dir_, daemon_->port());
    ASSERT_TRUE(nginx_->start()) << nginx_->error_log();
    auto c = nginx_->client();
    auto r = c->Get("/livez");
    ASSERT_TRUE(r) << nginx_->error_log();
    ASSERT_EQ(r->status, 200) << r->body;
    rss_before_ = rss_mib(daemon_->pid());
  }
  void TearDown() override {
    if (!daemon_) return;
    // The daemon is healthy and small after every attack.
    EXPECT_TRUE(daemon_->running());
    auto direct = daemon_->client();
    direct->set_read_timeout(5, 0);
    auto r = direct->Get("/livez");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_LT(rss_mib(daemon_->pid()), rss_before_ + 64) << "before: " << rss_before_;
    nginx_.reset();
    daemon_.reset();
    std::filesystem::remove_all(dir_);
  }

  int status_via_proxy(const std::string& path, int seconds) {
    auto c = nginx_->client();
    c->set_read_timeout(seconds, 0);
    auto r = c->Get(path);
    return r ? r->status : 0;
  }

  const std::string key_ = "0123456789abcdef-write";
  std::string dir_;
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<Nginx> nginx_;
  double rss_before_ = 0;
};

TEST_F(ProxyTest, RangeIsStrippedAndResponsesAreWhole) {
  auto c = nginx_->client();
  auto whole = c->Get("/v1/openapi.json");
  ASSERT_TRUE(whole);
  ASSERT_EQ(whole->status, 200);
  std::string ranges = "bytes=0-";
  for (int i = 1; i < 2700; ++i) ranges += ",0-";
  auto r = c->Get("/v1/openapi.json", {{"Range", ranges}});
  ASSERT_TRUE(r);
  EXPECT_LT(r->body.size(), 2 * whole->body.size()) << r->status;
  auto one = c->Get("/v1/openapi.json", {{"Range", "bytes=0-9"}});
  ASSERT_TRUE(one);
  EXPECT_EQ(one->status, 200);
  EXPECT_EQ(one->body.size(), whole->body.size());
}

TEST_F(ProxyTest, HugeRequestLinesAndHeaderBlocksStopAtTheProxy) {
  const auto line = flood(nginx_->port(), "GET /", std::string(1 << 16, 'a'), std::size_t{300} << 20);
  EXPECT_EQ(status_of(line.answer) / 100, 4) << line.answer.substr(0, 200);
  expect_problem_answer(line.answer, "request line");
  EXPECT_LT(line.sent, std::size_t{64} << 20);
  const std::string header = "X-Filler: " + std::string(8000, 'b') + "\r\n";
  const auto headers = flood(nginx_->port(), "GET /livez HTTP/1.1\r\nHost: x\r\n", header, 40000 * header.size());
  EXPECT_EQ(status_of(headers.answer) / 100, 4) << headers.answer.substr(0, 200);
  expect_problem_answer(headers.answer, "header block");
  EXPECT_LT(headers.sent, std::size_t{64} << 20);
  EXPECT_EQ(status_via_proxy("/livez", 5), 200);
}

TEST_F(ProxyTest, ChunkedBodiesPastTheLimitStopAtTheProxy) {
  const std::string chunk = "10000\r\n" + std::string(0x10000, 'c') + "\r\n";
  for (const std::string method : {"PRI", "POST", "GET"}) {
    const auto f = flood(nginx_->port(),
                         method + " /v1/verbs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + key_ +
                             "\r\nContent-Type: application/json\r\nTransfer-Encoding: Chunked\r\n\r\n",
                         chunk, std::size_t{400} << 20);
    EXPECT_EQ(status_of(f.answer) / 100, 4) << method << ": " << f.answer.substr(0, 300);
    expect_problem_answer(f.answer, method + " chunked");
    EXPECT_LT(f.sent, std::size_t{64} << 20) << method;
  }
}

TEST_F(ProxyTest, ARequestHiddenInARefusedBodyDoesNotRun) {
  const std::string body = json{{"name", "smuggled"}, {"roles", {"agent"}}}.dump();
  const std::string inner = "POST /v1/verbs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + key_ +
                            "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
                            "\r\n\r\n" + body;
  RawConnection conn(nginx_->port());
  ASSERT_TRUE(conn.send_all("POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
                            std::to_string(inner.size()) + "\r\n\r\n" + inner));
  const auto answer = conn.read_response(5000);
  EXPECT_EQ(status_of(answer), 401) << answer;
  auto c = nginx_->client();
  auto got = c->Get("/v1/verbs/smuggled", {{"Authorization", "Bearer " + key_}});
  ASSERT_TRUE(got);
  EXPECT_EQ(got->status, 404) << got->body;
}

TEST_F(ProxyTest, SlowSendersDoNotReachTheDaemon) {
  // More slow senders than verbd has threads (8 + 4 in tests) but fewer
  // than nginx's limit per client (16): nginx holds them, verbd sees none.
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 14; ++i) {
    slow.push_back(std::make_unique<RawConnection>(nginx_->port()));
    ASSERT_TRUE(slow.back()->send_all("POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{"));
  }
  std::atomic<bool> stop{false};
  std::thread trickle([&] {
    while (!stop) {
      for (auto& s : slow) s->send_all(" ");
      for (int i = 0; i < 10 && !stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  const auto t0 = Clock::now();
  EXPECT_EQ(status_via_proxy("/livez", 5), 200);
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(5));
  // And directly: none of them holds a daemon thread.
  auto direct = daemon_->client();
  direct->set_read_timeout(5, 0);
  auto r = direct->Get("/livez");
  EXPECT_TRUE(r && r->status == 200);
  stop = true;
  trickle.join();
}

TEST_F(ProxyTest, TheProxysOwnRefusalsAreProblems) {
  // A body over client_max_body_size, refused from its Content-Length: 413.
  RawConnection big(nginx_->port());
  ASSERT_TRUE(big.send_all("POST /v1/verbs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                           "Content-Length: 17000000\r\n\r\n"));
  const auto too_large = big.read_response(5000);
  EXPECT_EQ(status_of(too_large), 413) << too_large.substr(0, 300);
  expect_problem_answer(too_large, "413");
  EXPECT_EQ(body_of(too_large).value("type", std::string()), "urn:verbd:problem:body-too-large");
  // A request line nginx cannot parse: 400.
  RawConnection garbage(nginx_->port());
  ASSERT_TRUE(garbage.send_all("GARBAGE\r\n\r\n"));
  const auto bad = garbage.read_response(5000);
  EXPECT_EQ(status_of(bad), 400) << bad.substr(0, 300);
  expect_problem_answer(bad, "400");
  // A header line over large_client_header_buffers: 494, sent as 431.
  RawConnection header(nginx_->port());
  ASSERT_TRUE(header.send_all("GET /livez HTTP/1.1\r\nHost: x\r\nX-Long: " + std::string(20000, 'h') + "\r\n\r\n"));
  const auto long_header = header.read_response(5000);
  EXPECT_EQ(status_of(long_header), 431) << long_header.substr(0, 300);
  expect_problem_answer(long_header, "431");
  // A URI over large_client_header_buffers: 414.
  RawConnection uri(nginx_->port());
  ASSERT_TRUE(uri.send_all("GET /" + std::string(17000, 'u') + " HTTP/1.1\r\nHost: x\r\n\r\n"));
  const auto long_uri = uri.read_response(5000);
  EXPECT_EQ(status_of(long_uri), 414) << long_uri.substr(0, 300);
  expect_problem_answer(long_uri, "414");
  // verbd's own problems pass through unchanged.
  RawConnection unauth(nginx_->port());
  ASSERT_TRUE(unauth.send_all("GET /v1/verbs HTTP/1.1\r\nHost: x\r\n\r\n"));
  const auto refused = unauth.read_response(5000);
  EXPECT_EQ(status_of(refused), 401) << refused.substr(0, 300);
  expect_problem_answer(refused, "401");
  EXPECT_TRUE(body_of(refused).contains("instance")) << refused;  // verbd's, not nginx's
}

TEST_F(ProxyTest, AnUnreachableDaemonIsAProblemFromTheProxy) {
  // A second nginx whose upstream port has nobody listening: 502.
  const std::string dead_dir = dir_ + "/dead";
  std::filesystem::create_directories(dead_dir);
  Nginx dead(dead_dir, free_port());
  ASSERT_TRUE(dead.start()) << dead.error_log();
  RawConnection conn(dead.port());
  ASSERT_TRUE(conn.send_all("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
  const auto answer = conn.read_response(5000);
  EXPECT_EQ(status_of(answer), 502) << answer.substr(0, 300);
  expect_problem_answer(answer, "502");
  EXPECT_NE(answer.find("Retry-After: 1\r\n"), std::string::npos) << answer.substr(0, 300);
}

}  // namespace
}  // namespace verbd::testing
