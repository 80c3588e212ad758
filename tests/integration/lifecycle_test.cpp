// Operating the daemon: graceful SIGTERM (readiness fails, the in-flight
// request finishes, exit 0 quickly), API keys, flags and their env twins,
// refusal of a database file from a newer verbd.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "daemon.h"
#include "http_util.h"

namespace verbd::testing {
namespace {

TEST(Lifecycle, SigtermDrainsFinishesInFlightAndExitsZero) {
  const auto dir = temp_dir("sigterm");
  Daemon d(dir + "/verbd.db", {"--drain-seconds", "2"});
  ASSERT_TRUE(d.start());
  ASSERT_EQ(post(*d.client(), "/v1/verbs", {{"name", "go"}}).status, 201);

  const std::string body = json{{"label", "success"}, {"trace", {{"states", {{"A(x)"}, {"B(x)"}}}}}}.dump();
  RawConnection conn(d.port());
  ASSERT_TRUE(conn.send_all("POST /v1/verbs/go/demonstrations HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                            "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body.substr(0, 10)));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the request is being read
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(d.pid(), SIGTERM);
  // Draining: readiness fails first (as soon as the signal is handled; polled,
  // not slept for, so that a loaded machine's late handling does not fail it).
  int ready = 0;
  for (int i = 0; i < 150 && (ready = get(*d.client(), "/readyz").status) != 503; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(ready, 503);
  ASSERT_TRUE(conn.send_all(body.substr(10)));
  const std::string raw = conn.read_response();
  EXPECT_EQ(status_of(raw), 201) << raw;
  EXPECT_EQ(d.wait_exit(std::chrono::milliseconds(20000)), 0);
  // The 2 s drain, then the stop: a stop that hung would take the 20 s.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  // SQLite's: the WAL checkpointed into the file at the stop.
  EXPECT_FALSE(std::filesystem::exists(dir + "/verbd.db-wal") && std::filesystem::file_size(dir + "/verbd.db-wal") > 0)
      << "the WAL was not checkpointed";

  Daemon again(dir + "/verbd.db");
  ASSERT_TRUE(again.start());
  EXPECT_EQ(get(*again.client(), "/v1/verbs/go").body["demonstrations"], 1);
  std::filesystem::remove_all(dir);
}

TEST(Lifecycle, ApiKeysGuardReadsAndWrites) {
  const auto dir = temp_dir("keys");
  {
    std::ofstream keys(dir + "/keys");
    keys << "# scope name secret\nwrite ops 0123456789abcdef-write\nread dash 0123456789abcdef-read\n";
  }
  Daemon d(dir + "/verbd.db", {"--api-keys", dir + "/keys"});
  ASSERT_TRUE(d.start());
  auto c = d.client();
  const httplib::Headers w{{"Authorization", "Bearer 0123456789abcdef-write"}};
  const httplib::Headers r{{"Authorization", "Bearer 0123456789abcdef-read"}};
  expect_problem(post(*c, "/v1/verbs", {{"name", "go"}}), 401, "Authorization");
  expect_problem(post(*c, "/v1/verbs", {{"name", "go"}}, {{"Authorization", "Bearer wrong-key-0123456789"}}), 401);
  expect_problem(post(*c, "/v1/verbs", {{"name", "go"}}, r), 403);
  EXPECT_EQ(post(*c, "/v1/verbs", {{"name", "go"}}, w).status, 201);
  expect_problem(get(*c, "/v1/verbs"), 401);
  EXPECT_EQ(get(*c, "/v1/verbs", r).status, 200);
  EXPECT_EQ(get(*c, "/v1/verbs", w).status, 200);
  expect_problem(del(*c, "/v1/verbs/go", r), 403);
  // The scheme is case-insensitive; classify and recognize only read, so a
  // read key may use them (issue #17, finding 6).
  EXPECT_EQ(get(*c, "/v1/verbs", {{"Authorization", "bearer 0123456789abcdef-read"}}).status, 200);
  EXPECT_EQ(get(*c, "/v1/verbs", {{"Authorization", "BEARER 0123456789abcdef-write"}}).status, 200);
  const json trace{{"trace", {{"states", {{"A(r,h)"}}}}}};
  EXPECT_NE(post(*c, "/v1/classify", trace, r).status, 403);
  EXPECT_NE(post(*c, "/v1/recognize", trace, r).status, 403);
  EXPECT_NE(post(*c, "/v1/classify", trace, r).status, 401);
  expect_problem(post(*c, "/v1/streams", json::object(), r), 403);
  EXPECT_EQ(get(*c, "/livez").status, 200);
  EXPECT_EQ(get(*c, "/readyz").status, 200);
  EXPECT_EQ(get(*c, "/v1/openapi.json").status, 200);
  EXPECT_EQ(d.terminate(), 0);
  std::filesystem::remove_all(dir);
}

int run_verbd(const std::string& args, std::string* out) {
  const std::string cmd = std::string(VERBD_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p)) *out += buf;
  const int st = p ? pclose(p) : -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(Lifecycle, HelpShowsEveryFlagWithItsEnvTwinAndDefault) {
  std::string out;
  EXPECT_EQ(run_verbd("serve --help", &out), 0);
  for (const char* s : {"--listen", "VERBD_LISTEN", "127.0.0.1:8080", "--db", "VERBD_DB", "./verbd.db", "--http-threads",
                        "VERBD_HTTP_THREADS", "--workers", "VERBD_WORKERS", "--api-keys", "VERBD_API_KEYS",
                        "--log-level", "VERBD_LOG_LEVEL", "--max-body-bytes", "16777216"}) {
    EXPECT_NE(out.find(s), std::string::npos) << s << "\n" << out;
  }
}

TEST(Lifecycle, EnvironmentTwinsAreRead) {
  const auto dir = temp_dir("env");
  const std::string bin = VERBD_BINARY;
  std::string out;
  // The environment is read: a bad value there is reported like a bad flag.
  EXPECT_NE(0, run_verbd("serve --db " + dir + "/x.db --listen nonsense", &out));
  EXPECT_NE(out.find("--listen must be host:port"), std::string::npos) << out;
  FILE* p = popen(("VERBD_LISTEN=nonsense " + bin + " serve --db " + dir + "/x.db 2>&1").c_str(), "r");
  char buf[4096];
  out.clear();
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_NE(pclose(p), 0);
  EXPECT_NE(out.find("--listen must be host:port, e.g. 127.0.0.1:8080, not 'nonsense'"), std::string::npos) << out;
  EXPECT_NE(0, system(("VERBD_LOG_LEVEL=loud " + bin + " serve --db " + dir + "/x.db >/dev/null 2>&1").c_str()));
  std::filesystem::remove_all(dir);
}

TEST(Lifecycle, RefusesADatabaseFromANewerVerbd) {
  const auto dir = temp_dir("newer");
  const std::string db = dir + "/verbd.db";
  {
    Daemon d(db);
    ASSERT_TRUE(d.start());
    EXPECT_EQ(d.terminate(), 0);
  }
  if (pg_test_cluster()) {
    ASSERT_EQ(pg_exec(daemon_db(db), "INSERT INTO schema_version VALUES (99, 'later')"), "");
  } else {
    ASSERT_EQ(system(("sqlite3 " + db + " 'PRAGMA user_version=99' >/dev/null 2>&1").c_str()), 0)
        << "needs the sqlite3 shell (deploy/install-deps.sh installs it)";
  }
  std::string out;
  EXPECT_EQ(run_verbd("serve --listen 127.0.0.1:0 --db '" + daemon_db(db) + "'", &out), 1);
  EXPECT_NE(out.find("newer than this verbd knows"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace verbd::testing
