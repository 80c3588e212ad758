// `verbd worker` processes on one PostgreSQL database with a `verbd serve
// --workers 0` API process (issue #20): 20 teaching episodes of go posted
// through the API, run by two worker processes, one SIGKILLed while it runs
// a job: every job ends exactly once with one stored outcome (its lease
// expired and the other worker ran it again, attempts recorded), one robot
// demonstration per succeeded episode; a job's SSE stream, read through the
// API process, ends with its outcome; a cancel posted to the API reaches the
// worker running the job; the worker's ops port answers /livez, /readyz and
// /metrics, and SIGTERM hands its job back. A worker also builds the models
// of verbs changed through the store (no `serve` process runs), unless
// --train=false. Skips without
// VERBD_TEST_POSTGRES; the refusal of a SQLite file always runs.
#include <gtest/gtest.h>
#include <sys/prctl.h>

#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "core/sim/scenario.h"
#include "daemon.h"
#include "http_util.h"
#include "support/open_field.h"
#include "storage/open_store.h"
#include "support/pg_test_db.h"

namespace verbd::testing {
namespace {

using namespace std::chrono_literals;

// A `verbd worker` child process; its ops port read from its first line.
class WorkerProcess {
 public:
  WorkerProcess(std::string db, std::vector<std::string> extra) : db_(std::move(db)), extra_(std::move(extra)) {}
  ~WorkerProcess() { kill_hard(); }
  bool start() {
    int out[2];
    if (pipe(out) != 0) return false;
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<std::string> args = {VERBD_BINARY, "worker", "--db", db_, "--listen", "127.0.0.1:0",
                                       "--log-level", "warn"};
      args.insert(args.end(), extra_.begin(), extra_.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(VERBD_BINARY, argv.data());
      _exit(127);
    }
    close(out[1]);
    FILE* f = fdopen(out[0], "r");
    char line[512] = {0};
    const bool got = f != nullptr && std::fgets(line, sizeof line, f) != nullptr;
    if (f != nullptr) std::fclose(f);
    if (!got) return false;
    const std::string s(line);  // "verbd worker HOST:PID:N: ops on http://127.0.0.1:PORT"
    const auto at = s.find("http://127.0.0.1:");
    if (at == std::string::npos) return false;
    port_ = std::stoi(s.substr(at + 17));
    id_ = s.substr(13, s.find(": ops") - 13);
    return true;
  }
  httplib::Client ops() const { return httplib::Client("127.0.0.1", port_); }
  const std::string& id() const { return id_; }
  int terminate() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // SIGSTOP / SIGCONT: a stopped worker stores nothing, so what the store
  // shows of its jobs then stays true until it is killed or resumed.
  void pause() const { ::kill(pid_, SIGSTOP); }
  void resume() const { ::kill(pid_, SIGCONT); }
  void kill_hard() { kill_and_reap(pid_); }

 private:
  std::string db_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
  int port_ = 0;
  std::string id_;
};

const std::vector<std::string> kWorkerFlags = {"--workers", "1", "--lease-seconds", "2", "--lease-renew-seconds", "0.5"};

std::int64_t set_up(httplib::Client& c) {
  EXPECT_EQ(post(c, "/v1/verbs", {{"name", "go"}, {"roles", {"agent", "place"}}}).status, 201);
  auto s = post(c, "/v1/scenarios",
                {{"name", "open"}, {"scenarios", {sim::scenario_to_json(open_field(2, 0))}}});
  EXPECT_EQ(s.status, 201) << s.body.dump();
  return s.body.value("id", std::int64_t{0});
}

std::int64_t post_episode(httplib::Client& c, std::int64_t set, int max_actions, int iterations) {
  auto a = post(c, "/v1/verbs/go/episodes",
                {{"scenario", set}, {"index", 0}, {"max_actions", max_actions}, {"iterations", iterations}});
  EXPECT_EQ(a.status, 202) << a.body.dump();
  return a.body.value("id", std::int64_t{0});
}

bool ended(const json& j) {
  const auto s = j.value("status", "");
  return s == "succeeded" || s == "failed" || s == "cancelled";
}

// The event names of a job's stream through `c`, until the server ends it.
std::vector<std::string> event_names(httplib::Client& c, std::int64_t id) {
  c.set_read_timeout(60, 0);
  std::string text;
  auto res = c.Get("/v1/executions/" + std::to_string(id) + "/events", [&](const char* data, std::size_t n) {
    text.append(data, n);
    return true;
  });
  EXPECT_TRUE(res);
  std::vector<std::string> names;
  for (std::size_t pos = 0; (pos = text.find("event: ", pos)) != std::string::npos;) {
    const auto nl = text.find('\n', pos);
    names.push_back(text.substr(pos + 7, nl - pos - 7));
    pos = nl;
  }
  return names;
}

TEST(WorkersTest, AWorkerRefusesASqliteFile) {
  const std::string cmd = std::string(VERBD_BINARY) + " worker --db /tmp/verbd-worker-refused.db 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  EXPECT_EQ(WEXITSTATUS(pclose(p)), 1);
  EXPECT_NE(out.find("SQLite file"), std::string::npos) << out;
  EXPECT_NE(out.find("verbd serve --workers N"), std::string::npos) << out;
}

TEST(WorkersTest, JobsEndOnceAcrossWorkerProcessesWhenOneIsKilled) {
  auto db = fresh_pg_database("workers");
  if (!db) GTEST_SKIP() << "VERBD_TEST_POSTGRES is not set";
  Daemon api(*db, {"--workers", "0", "--execution-queue", "100"});
  ASSERT_TRUE(api.start());
  auto c = api.client();
  const auto set = set_up(*c);
  constexpr int kJobs = 20;
  std::vector<std::int64_t> ids;
  for (int k = 0; k < kJobs; ++k) ids.push_back(post_episode(*c, set, 12, 150));

  WorkerProcess w1(*db, kWorkerFlags), w2(*db, kWorkerFlags);
  ASSERT_TRUE(w1.start());
  {
    auto ops = w1.ops();
    auto live = ops.Get("/livez");
    ASSERT_TRUE(live);
    EXPECT_EQ(live->status, 200);
    auto ready = ops.Get("/readyz");
    ASSERT_TRUE(ready);
    EXPECT_EQ(ready->status, 200);
  }
  // SIGKILL w1 while it runs a job (alone, it has one soon). A job seen
  // running may be finishing as it is seen: w1 is stopped first, and killed
  // only if its job is still running after any COMMIT it had sent landed.
  std::int64_t killed_job = 0;
  for (int i = 0; i < 1500 && killed_job == 0; ++i) {
    std::int64_t seen = 0;
    auto running = get(*c, "/v1/executions?verb=go&status=running");
    for (const auto& e : running.body["executions"])
      if (e.value("worker", "") == w1.id()) seen = e["id"];
    if (seen == 0) {
      std::this_thread::sleep_for(10ms);
      continue;
    }
    w1.pause();
    std::this_thread::sleep_for(300ms);
    auto still = get(*c, "/v1/executions/" + std::to_string(seen));
    if (still.body.value("status", "") == "running" && still.body.value("worker", "") == w1.id()) {
      killed_job = seen;
    } else {
      w1.resume();
    }
  }
  ASSERT_NE(killed_job, 0) << "worker 1 never ran a job";
  w1.kill_hard();
  ASSERT_TRUE(w2.start());

  std::map<std::int64_t, json> outcome;
  for (auto id : ids) outcome[id] = wait_for(*c, "/v1/executions/" + std::to_string(id), ended, 120);
  int succeeded = 0, retried = 0;
  for (const auto& [id, j] : outcome) {
    EXPECT_TRUE(ended(j)) << j.dump();
    if (j["status"] == "succeeded") ++succeeded;
    if (j["attempts"].get<int>() > 1) ++retried;
    EXPECT_TRUE(!j.contains("worker") || j.at("worker").is_null()) << j.dump();  // at(): a const [] of a missing key asserts
  }
  EXPECT_EQ(succeeded, kJobs);
  EXPECT_GE(retried, 1);
  EXPECT_EQ(outcome[killed_job]["attempts"], 2);
  // One robot demonstration per succeeded episode: no outcome was stored twice.
  auto verb = get(*c, "/v1/verbs/go");
  EXPECT_EQ(verb.body.value("demonstrations", -1), succeeded) << verb.body.dump();
  std::set<std::int64_t> demos;
  for (const auto& [id, j] : outcome) demos.insert(j["demonstration"].get<std::int64_t>());
  EXPECT_EQ(demos.size(), static_cast<std::size_t>(succeeded));

  // The killed job's story through the API process: two attempts, one outcome.
  auto names = event_names(*c, killed_job);
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "queued");
  EXPECT_EQ(names.back(), "succeeded");
  EXPECT_EQ(std::count(names.begin(), names.end(), "started"), 2);
  EXPECT_EQ(std::count(names.begin(), names.end(), "succeeded"), 1);

  {
    auto ops = w2.ops();
    auto m = ops.Get("/metrics");
    ASSERT_TRUE(m);
    EXPECT_NE(m->body.find("verbd_worker_jobs_claimed_total"), std::string::npos);
    EXPECT_NE(m->body.find("verbd_worker_lease_renewals_failed_total 0"), std::string::npos) << m->body;
  }

  // A cancel through the API reaches the worker that runs the job.
  const auto long_job = post_episode(*c, set, 400, 1000);
  wait_for(*c, "/v1/executions/" + std::to_string(long_job),
           [](const json& j) { return j.value("status", "") == "running"; }, 60);
  const auto asked = std::chrono::steady_clock::now();
  auto cancel = post(*c, "/v1/executions/" + std::to_string(long_job) + ":cancel", json::object());
  EXPECT_EQ(cancel.status, 202) << cancel.body.dump();
  auto done = wait_for(*c, "/v1/executions/" + std::to_string(long_job), ended, 30);
  EXPECT_EQ(done["status"], "cancelled");
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 10s);

  // SIGTERM: the worker hands its running job back.
  const auto handed = post_episode(*c, set, 400, 1000);
  wait_for(*c, "/v1/executions/" + std::to_string(handed),
           [](const json& j) { return j.value("status", "") == "running"; }, 60);
  EXPECT_EQ(w2.terminate(), 0);
  auto back = get(*c, "/v1/executions/" + std::to_string(handed));
  EXPECT_EQ(back.body["status"], "queued") << back.body.dump();
  EXPECT_EQ(back.body["attempts"], 2);
  EXPECT_EQ(post(*c, "/v1/executions/" + std::to_string(handed) + ":cancel", json::object()).body["status"],
            "cancelled");
  EXPECT_EQ(api.terminate(), 0);
}

// Labelled demonstrations written straight into the shared store, with no
// `serve` process: a worker's trainer builds the verb's models; one started
// with --train=false leaves them unbuilt.
TEST(WorkersTest, AWorkerBuildsTheModelsOfVerbsThatChanged) {
  auto db = fresh_pg_database("worker-train");
  if (!db) GTEST_SKIP() << "VERBD_TEST_POSTGRES is not set";
  auto opened = storage::open_store(*db, {});
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  auto store = std::move(opened).value();
  ASSERT_TRUE(store->create_verb("wander", {"agent"}, std::nullopt).ok());
  for (int k = 0; k < 3; ++k) {
    storage::NewDemonstration d;
    d.label = Label::kSuccess;
    d.binding = {{"agent", "r2"}};
    d.trace_format = "fluents";
    d.trace_json = "{}";
    for (int f = 0; f < 4 + k; ++f) d.relational.fluents.push_back({"P" + std::to_string(f % 3) + "(r2)", f, f + 2});
    d.relational.length = 8 + k;
    ASSERT_TRUE(store->add_demonstration("wander", d, std::nullopt).ok());
  }
  auto trained = [&] {
    auto v = store->find_verb("wander");
    return v.ok() && v->changes > 0 && v->trained_through == v->changes;
  };

  {
    WorkerProcess idle(*db, {"--workers", "1", "--train", "false"});
    ASSERT_TRUE(idle.start());
    std::this_thread::sleep_for(1500ms);  // past the trainer's 1 s backlog poll, had it one
    EXPECT_FALSE(trained());
    EXPECT_EQ(store->get_model("wander", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
    EXPECT_EQ(idle.terminate(), 0);
  }
  WorkerProcess builder(*db, {"--workers", "1"});
  ASSERT_TRUE(builder.start());
  for (int i = 0; i < 300 && !trained(); ++i) std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(trained());
  auto model = store->get_model("wander", ModelKind::kSignature);
  ASSERT_TRUE(model.ok()) << model.error().message;
  EXPECT_EQ(model->trained_on.size(), 3u);
  EXPECT_TRUE(store->get_model("wander", ModelKind::kVfsmPositive).ok());
  auto m = builder.ops().Get("/metrics");
  ASSERT_TRUE(m);
  const auto at = m->body.find("\nverbd_worker_model_builds_total ");
  ASSERT_NE(at, std::string::npos) << m->body;
  EXPECT_GE(std::stod(m->body.substr(at + 33)), 1.0) << m->body;
  EXPECT_EQ(builder.terminate(), 0);
}

}  // namespace
}  // namespace verbd::testing
