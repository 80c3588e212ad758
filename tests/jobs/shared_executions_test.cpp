// Executions on a shared store (issue #20), in one test process: an "API"
// Executions without workers submits, reads events and cancels, while
// other Executions objects — each its own worker identity, as `verbd
// worker` processes are — claim and run the jobs. Every job ends exactly
// once; the events of a job run by a worker are read through the API side
// (ids in order, one final event); a cancel made through the API side
// reaches the worker within its poll; a worker that stops hands its
// running job back (queued, attempts + 1) and another runs it to the end;
// a job whose worker died (its lease never renewed) is claimed again after
// the lease. The jobs are teaching episodes of go, which plan from an
// empty model (no training needed). On every store backend
// (tests/storage/store_backends.h): SQLite, and PostgreSQL when
// VERBD_TEST_POSTGRES names a cluster.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <future>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include "core/sim/scenario.h"
#include "server/jobs/executions.h"
#include "storage/sqlite_store.h"
#include "storage/store_backends.h"
#include "support/fault_vfs.h"
#include "support/open_field.h"

namespace verbd::jobs {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using storage::JobStatus;

// Verb go and a scenario set of one open field in `store`; the set's id.
std::int64_t add_go_and_open_field(storage::Store& store) {
  EXPECT_TRUE(store.create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const json scenarios = json::array({sim::scenario_to_json(verbd::testing::open_field(2, 0))});
  auto set = store.create_scenario_set("open", scenarios.dump(), 1, std::nullopt);
  EXPECT_TRUE(set.ok());
  return set.ok() ? set->id : 0;
}

// A teaching episode of go on scenario 0 of `set`.
storage::NewExecution go_episode(std::int64_t set, std::int32_t max_actions, std::int32_t iterations) {
  ExecutionRequest r;
  r.binding = {{"agent", "person"}, {"place", "place"}};
  r.iterations = iterations;
  r.max_actions = max_actions;
  return {"go", set, 0, r.to_json().dump(), true};
}

// Job `id`'s record once `done` holds of it, or as it is after `limit`.
storage::ExecutionRecord wait_for_record(storage::Store& store, std::int64_t id,
                                         const std::function<bool(const storage::ExecutionRecord&)>& done,
                                         std::chrono::seconds limit = 60s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  for (;;) {
    auto rec = store.get_execution(id);
    EXPECT_TRUE(rec.ok());
    if (!rec.ok() || done(*rec) || std::chrono::steady_clock::now() > deadline) return rec.ok() ? *rec : storage::ExecutionRecord{};
    std::this_thread::sleep_for(20ms);
  }
}

bool is_running(const storage::ExecutionRecord& r) { return r.status == JobStatus::kRunning; }

// Whether `ex`'s threads run `n` jobs within 60 s. The store says a job is
// running once its claim is written; the thread counts it a moment later,
// so a test that waits for that count to drop must first see it rise.
bool runs_jobs(const Executions& ex, int n) {
  for (int i = 0; i < 6000 && ex.running() < n; ++i) std::this_thread::sleep_for(10ms);
  return ex.running() >= n;
}

bool ended(const storage::ExecutionRecord& r) {
  return r.status == JobStatus::kSucceeded || r.status == JobStatus::kFailed || r.status == JobStatus::kCancelled;
}

// The options of a process on the shared store with `workers` threads
// (0: an API replica), with a short lease, renewal and poll.
ExecutionOptions shared(int workers) {
  ExecutionOptions o;
  o.workers = workers;
  o.queue_capacity = 100;
  o.shared_store = true;
  o.lease = 1000ms;
  o.renew_every = 200ms;
  o.poll = 50ms;
  return o;
}

// A SQLite store on a new file `name` in the scratch folder
// (fresh_scratch_db), opened with `so` (whose path it sets); null, with a
// failure, when it cannot be opened.
std::unique_ptr<storage::SqliteStore> scratch_sqlite_store(const std::string& name, storage::SqliteOptions& so) {
  so.path = storage::testing::fresh_scratch_db(name);
  auto opened = storage::SqliteStore::open(so);
  EXPECT_TRUE(opened.ok()) << opened.error().message;
  return opened.ok() ? std::move(opened).value() : nullptr;
}

// A SQLite store on a file of its own (`name` in the scratch folder) whose
// writes give up after 50 ms of waiting for the file's write lock, so that
// another connection holding it (WriteLock) makes them fail: kUnavailable,
// the database failing for now.
std::unique_ptr<storage::Store> impatient_sqlite_store(const std::string& name, std::string* path) {
  storage::SqliteOptions so;
  so.busy_timeout_ms = 50;
  auto store = scratch_sqlite_store(name, so);
  *path = so.path;
  return store;
}

// Another connection's write lock on a SQLite file, held until release().
// Taking it waits out a write the store is making at that moment (a lease
// renewal or a progress event: without the wait about one try in 16 was
// refused busy).
class WriteLock {
 public:
  explicit WriteLock(const std::string& path) {
    held_ = sqlite3_open(path.c_str(), &db_) == SQLITE_OK && sqlite3_busy_timeout(db_, 10000) == SQLITE_OK &&
            sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) == SQLITE_OK;
  }
  ~WriteLock() { release(); }
  WriteLock(const WriteLock&) = delete;
  WriteLock& operator=(const WriteLock&) = delete;
  bool held() const { return held_; }
  void release() {
    if (db_ == nullptr) return;
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
    db_ = nullptr;
  }

 private:
  sqlite3* db_ = nullptr;
  bool held_ = false;
};

// The text of job `id`'s event stream through `ex`, until the stream ends
// (`*finished`) or 30 s pass.
std::string stream_text(Executions& ex, std::int64_t id, bool* finished) {
  *finished = false;
  auto reader = ex.events(id);
  EXPECT_TRUE(reader.ok());
  if (!reader.ok()) return "";
  std::int64_t after = 0;
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!*finished && std::chrono::steady_clock::now() < deadline) text += (*reader)(&after, 500ms, finished);
  return text;
}

class SharedExecutionsTest : public ::testing::TestWithParam<storage::testing::Backend> {
 protected:
  void SetUp() override {
    std::string tag = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(tag.begin(), tag.end(), '/', '_');
    store_ = GetParam().open(tag);
    if (!store_ && GetParam().name == "sqlite") FAIL() << GetParam().skip_reason;
    if (!store_) GTEST_SKIP() << GetParam().skip_reason;
    set_ = add_go_and_open_field(*store_);
  }
  void TearDown() override {
    workers_.clear();
    api_.reset();
    store_.reset();
  }
  void start_api() {
    api_ = std::make_unique<Executions>(*store_, shared(0));
    ASSERT_TRUE(api_->start().ok());
  }
  Executions& add_worker() {
    workers_.push_back(std::make_unique<Executions>(*store_, shared(1)));
    EXPECT_TRUE(workers_.back()->start().ok());
    return *workers_.back();
  }
  std::int64_t submit(std::int32_t max_actions, std::int32_t iterations) {
    auto rec = api_->submit(go_episode(set_, max_actions, iterations));
    EXPECT_TRUE(rec.ok()) << rec.error().message;
    return rec.ok() ? rec->id : 0;
  }
  storage::ExecutionRecord wait_for(std::int64_t id, const std::function<bool(const storage::ExecutionRecord&)>& done,
                                    std::chrono::seconds limit = 60s) {
    return wait_for_record(*store_, id, done, limit);
  }
  // The names of the job's events through the API side, in order.
  std::vector<std::string> event_names(std::int64_t id) {
    std::vector<std::string> names;
    for (const auto& e : read_events(id)) names.push_back(e.second);
    return names;
  }
  // The job's events through the API side, until its stream ends.
  std::vector<std::pair<std::int64_t, std::string>> read_events(std::int64_t id) {
    auto reader = api_->events(id);
    EXPECT_TRUE(reader.ok());
    std::vector<std::pair<std::int64_t, std::string>> out;
    if (!reader.ok()) return out;
    std::int64_t after = 0;
    bool finished = false;
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (!finished && std::chrono::steady_clock::now() < deadline) {
      const std::string text = (*reader)(&after, 500ms, &finished);
      std::size_t pos = 0;
      while ((pos = text.find("id: ", pos)) != std::string::npos) {
        const auto nl = text.find('\n', pos);
        const auto id_value = std::stoll(text.substr(pos + 4, nl - pos - 4));
        const auto ev = text.find("event: ", nl);
        const auto ev_end = text.find('\n', ev);
        out.emplace_back(id_value, text.substr(ev + 7, ev_end - ev - 7));
        pos = ev_end;
      }
    }
    EXPECT_TRUE(finished);
    return out;
  }

  std::unique_ptr<storage::Store> store_;
  std::int64_t set_ = 0;
  std::unique_ptr<Executions> api_;
  std::vector<std::unique_ptr<Executions>> workers_;
};

TEST_P(SharedExecutionsTest, WorkersRunTheJobsOnceAndTheApiSideServesTheirEvents) {
  start_api();
  std::vector<std::int64_t> ids;
  for (int k = 0; k < 4; ++k) ids.push_back(submit(3, 30));
  EXPECT_EQ(api_->queued(), 4u);
  Executions& w1 = add_worker();
  Executions& w2 = add_worker();
  for (auto id : ids) {
    auto rec = wait_for(id, ended);
    EXPECT_EQ(rec.status, JobStatus::kSucceeded) << id << ": " << rec.error.value_or("");
    EXPECT_EQ(rec.attempts, 1);
    EXPECT_FALSE(rec.worker);
    EXPECT_TRUE(rec.demonstration_id);  // the episode's robot trace, stored once
    auto events = read_events(id);
    ASSERT_GE(events.size(), 3u);
    EXPECT_EQ(events.front().second, "queued");
    EXPECT_EQ(events[1].second, "started");
    EXPECT_EQ(events.back().second, "succeeded");
    for (std::size_t k = 0; k < events.size(); ++k) EXPECT_EQ(events[k].first, static_cast<std::int64_t>(k + 1));
  }
  EXPECT_EQ(w1.claimed() + w2.claimed(), 4u);
  EXPECT_EQ(api_->claimed(), 0u);
  EXPECT_EQ(store_->get_verb("go")->demonstrations, 4);
}

TEST_P(SharedExecutionsTest, ACancelThroughTheApiSideReachesTheWorker) {
  start_api();
  add_worker();
  const auto id = submit(400, 1000);  // minutes of planning if not stopped
  wait_for(id, is_running);
  std::this_thread::sleep_for(200ms);
  const auto asked = std::chrono::steady_clock::now();
  auto c = api_->cancel(id);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ((*c)["status"], "running");
  EXPECT_EQ((*c)["cancel_requested"], true);
  auto rec = wait_for(id, ended, 20s);
  const auto took = std::chrono::steady_clock::now() - asked;
  EXPECT_EQ(rec.status, JobStatus::kCancelled);
  // The poll (50 ms here) plus one planner decision.
  EXPECT_LT(took, 10s);
  auto events = read_events(id);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().second, "cancelled");
  EXPECT_EQ(api_->cancel(id).error().code, ErrorCode::kConflict);
}

TEST_P(SharedExecutionsTest, AStoppingWorkerHandsItsJobBackToAnother) {
  start_api();
  const auto id = submit(400, 1000);
  {
    Executions& w1 = add_worker();
    wait_for(id, is_running);
    w1.shutdown();  // SIGTERM of a worker process
  }
  auto back = store_->get_execution(id);
  EXPECT_EQ(back->status, JobStatus::kQueued);
  EXPECT_EQ(back->attempts, 2);
  EXPECT_FALSE(back->worker);
  add_worker();
  wait_for(id, is_running);
  ASSERT_TRUE(api_->cancel(id).ok());
  auto rec = wait_for(id, ended, 20s);
  EXPECT_EQ(rec.status, JobStatus::kCancelled);
  EXPECT_EQ(rec.attempts, 2);
  const auto names = event_names(id);
  // queued, started, progress…, queued (handed back), started, progress…, cancelled.
  EXPECT_EQ(std::count(names.begin(), names.end(), "started"), 2);
  EXPECT_EQ(std::count(names.begin(), names.end(), "queued"), 2);
  EXPECT_EQ(names.back(), "cancelled");
}

TEST_P(SharedExecutionsTest, AJobOfADeadWorkerIsClaimedAgainAfterItsLease) {
  start_api();
  const auto id = submit(3, 30);
  // A worker that claimed it and died: its lease (300 ms) is never renewed.
  auto dead = store_->claim_execution("dead-worker", 300ms, {});
  ASSERT_TRUE(dead.ok() && dead->has_value());
  add_worker();
  auto rec = wait_for(id, ended);
  EXPECT_EQ(rec.status, JobStatus::kSucceeded) << rec.error.value_or("");
  EXPECT_EQ(rec.attempts, 2);
  // It comes back: its outcome is refused, the stored one stays.
  storage::ExecutionUpdate late{JobStatus::kFailed, std::nullopt, "late", std::nullopt};
  late.worker = "dead-worker";
  EXPECT_EQ(store_->update_execution(id, late).error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->get_execution(id)->status, JobStatus::kSucceeded);
}

// A row a worker holds that none of its threads runs (its outcome could not
// be stored, so it stayed running): the keeper must not renew its lease for
// ever but hand it back, so that it runs again.
TEST_P(SharedExecutionsTest, ARowTheWorkerHoldsButDoesNotRunIsHandedBack) {
  start_api();
  Executions& w = add_worker();  // one thread
  const auto busy = submit(400, 1000);
  wait_for(busy, is_running);
  const auto orphan = submit(3, 30);
  // Taken under the worker's name while its only thread is busy: as if its
  // outcome had failed to store, the row is "running" on w with no thread.
  auto held = store_->claim_execution(w.worker_id(), 10s, {});
  ASSERT_TRUE(held.ok() && held->has_value());
  ASSERT_EQ((*held)->id, orphan);
  auto back = wait_for(orphan, [](const auto& r) { return r.status != JobStatus::kRunning; }, 10s);
  EXPECT_EQ(back.status, JobStatus::kQueued);  // renewals every 200 ms: handed back at the second
  EXPECT_EQ(back.attempts, 2);
  EXPECT_FALSE(back.worker);
  EXPECT_EQ(store_->get_execution(busy)->status, JobStatus::kRunning);  // the job it runs keeps its lease
  ASSERT_TRUE(api_->cancel(busy).ok());
  auto rec = wait_for(orphan, ended);
  EXPECT_EQ(rec.status, JobStatus::kSucceeded) << rec.error.value_or("");
  EXPECT_EQ(rec.attempts, 2);
  const auto names = event_names(orphan);
  EXPECT_EQ(std::count(names.begin(), names.end(), "queued"), 2);  // submitted, handed back
  EXPECT_EQ(names.back(), "succeeded");
}

// The database is unavailable while a job ends (another connection holds
// the SQLite file's write lock, so every write is refused busy,
// kUnavailable): the job's outcome is not stored, and neither is a final
// event — a reader would stop at it, and the job is not over. Once the lock
// is gone the keeper, renewing the lease of the worker's other running job,
// finds the row held but not running and hands it back (queued, in the
// same transaction as its event); the worker's free thread runs it again to
// its one stored outcome.
TEST_P(SharedExecutionsTest, AJobWhoseOutcomeCouldNotBeStoredIsHandedBackAndRunsAgain) {
  if (GetParam().name != "sqlite") GTEST_SKIP() << "the write lock of a SQLite file, taken from outside";
  api_.reset();
  std::string path;
  store_ = impatient_sqlite_store("outcome-busy.db", &path);
  ASSERT_NE(store_, nullptr);
  set_ = add_go_and_open_field(*store_);
  start_api();
  auto o = shared(2);
  o.lease = 10s;  // no lease runs out while the lock is held
  workers_.push_back(std::make_unique<Executions>(*store_, o));
  ASSERT_TRUE(workers_.back()->start().ok());
  Executions& w = *workers_.back();
  const auto busy = submit(400, 1000);
  wait_for(busy, is_running);
  const auto id = submit(10, 1000);  // about a second: still running once locked
  wait_for(id, is_running);
  ASSERT_TRUE(runs_jobs(w, 2));

  WriteLock lock(path);
  ASSERT_TRUE(lock.held());
  for (int i = 0; i < 6000 && w.running() > 1; ++i) std::this_thread::sleep_for(10ms);
  const int running_while_locked = w.running();
  auto during = store_->get_execution(id);  // reads go on
  lock.release();
  ASSERT_EQ(running_while_locked, 1) << "the job never ended";
  ASSERT_TRUE(during.ok());
  EXPECT_EQ(during->status, JobStatus::kRunning);  // its outcome was refused

  auto rec = wait_for(id, ended);
  EXPECT_EQ(rec.status, JobStatus::kSucceeded) << rec.error.value_or("");
  EXPECT_EQ(rec.attempts, 2);
  const auto names = event_names(id);
  EXPECT_EQ(std::count(names.begin(), names.end(), "failed"), 0);
  EXPECT_EQ(std::count(names.begin(), names.end(), "succeeded"), 1);
  ASSERT_EQ(std::count(names.begin(), names.end(), "started"), 2);
  // queued, started, …, queued (the hand-back), started, …, succeeded.
  const auto second = std::find(std::find(names.begin(), names.end(), "started") + 1, names.end(), "started");
  EXPECT_EQ(std::count(names.begin(), second, "queued"), 2);
  EXPECT_EQ(names.back(), "succeeded");
  ASSERT_TRUE(api_->cancel(busy).ok());
  wait_for(busy, ended, 20s);
}

// A job whose attempts all ended without an outcome (two workers that
// claimed it and died) is not run a third time with max_attempts 2: it fails,
// saying why, with one final event.
TEST_P(SharedExecutionsTest, AJobPastItsAttemptsFailsInsteadOfRunning) {
  start_api();
  const auto id = submit(3, 30);
  for (const char* dead : {"dead-1", "dead-2"}) {
    std::optional<storage::ExecutionRecord> claimed;
    for (int i = 0; i < 200 && !claimed; ++i) {  // the previous lease (100 ms) runs out first
      auto c = store_->claim_execution(dead, 100ms, {});
      ASSERT_TRUE(c.ok());
      if (c->has_value()) claimed = **c;
      else std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(claimed) << dead;
  }
  auto o = shared(1);
  o.max_attempts = 2;
  workers_.push_back(std::make_unique<Executions>(*store_, o));
  ASSERT_TRUE(workers_.back()->start().ok());
  auto rec = wait_for(id, ended);
  EXPECT_EQ(rec.status, JobStatus::kFailed);
  EXPECT_EQ(rec.attempts, 3);
  EXPECT_NE(rec.error.value_or("").find("gave up after 2 attempts"), std::string::npos) << rec.error.value_or("");
  auto events = read_events(id);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().second, "failed");
}

TEST_P(SharedExecutionsTest, AQueuedJobIsCancelledAtOnceAndTheQueueIsBounded) {
  auto o = shared(0);
  o.queue_capacity = 2;
  api_ = std::make_unique<Executions>(*store_, o);
  ASSERT_TRUE(api_->start().ok());
  const auto a = submit(3, 30);
  submit(3, 30);
  ExecutionRequest r;
  r.binding = {{"agent", "person"}, {"place", "place"}};
  auto full = api_->submit({"go", set_, 0, r.to_json().dump(), true});
  ASSERT_FALSE(full.ok());
  EXPECT_EQ(full.error().where, kQueueFull);
  auto c = api_->cancel(a);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ((*c)["status"], "cancelled");
  auto events = read_events(a);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events.back().second, "cancelled");
  EXPECT_TRUE(api_->submit({"go", set_, 0, r.to_json().dump(), true}).ok());  // room again
}

// A worker told to stop (SIGTERM) while it claims a job: shutdown() stops the
// jobs running at that moment, and the one whose claim was being written
// stops as well, handed back, instead of running to its end while the
// shutdown waits (with no keeper left to renew its lease or pass on a
// cancel: the keeper had stopped, nothing running). The claim is caught in
// its COMMIT by a slow disk (every fsync 400 ms longer).
TEST(WorkerShutdownTest, AJobClaimedWhileTheWorkerStopsIsHandedBack) {
  using verbd::testing::FaultVfs;
  struct SlowDisk {
    SlowDisk() { FaultVfs::instance().reset(); }
    ~SlowDisk() { FaultVfs::instance().reset(); }
  } slow_disk;
  storage::SqliteOptions so;
  so.vfs = FaultVfs::kName;
  auto store = scratch_sqlite_store("claim-at-shutdown.db", so);
  ASSERT_NE(store, nullptr);
  const auto set = add_go_and_open_field(*store);
  Executions api(*store, shared(0));
  ASSERT_TRUE(api.start().ok());
  FaultVfs::instance().set_sync_delay(400ms);
  auto job = api.submit(go_episode(set, 100, 1000));  // 15 s or more of planning
  ASSERT_TRUE(job.ok()) << job.error().message;
  // Nothing else writes now: the next write is the new worker's claim,
  // whose COMMIT then waits for its slow fsync.
  const int before = FaultVfs::instance().writes();
  Executions worker(*store, shared(1));
  ASSERT_TRUE(worker.start().ok());
  for (int i = 0; i < 5000 && FaultVfs::instance().writes() == before; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_GT(FaultVfs::instance().writes(), before) << "the worker never claimed the job";
  auto stopping = std::async(std::launch::async, [&] { worker.shutdown(); });
  EXPECT_EQ(stopping.wait_for(10s), std::future_status::ready) << "the shutdown waits for the job claimed meanwhile";
  stopping.wait();
  const auto rec = store->get_execution(job->id);
  ASSERT_TRUE(rec.ok());
  EXPECT_EQ(rec->status, JobStatus::kQueued);
  EXPECT_EQ(rec->attempts, 2);  // it was claimed, and handed back
  EXPECT_FALSE(rec->worker);
}

// One process on a SQLite file: a job whose outcome could not be stored
// (the file's write lock held from outside) stays running in the store and
// is claimed again once its lease runs out. The new attempt gets an event
// log of its own (the first one was closed), whose stream ends with the
// stored outcome.
TEST(LocalExecutionsTest, AJobRunAgainAfterItsOutcomeWasLostGetsALogOfItsOwn) {
  std::string path;
  auto store = impatient_sqlite_store("local-outcome-busy.db", &path);
  ASSERT_NE(store, nullptr);
  const auto set = add_go_and_open_field(*store);
  ExecutionOptions o;
  o.workers = 1;
  o.lease = 500ms;
  o.renew_every = 100ms;
  Executions ex(*store, o);
  ASSERT_TRUE(ex.start().ok());
  const auto job = ex.submit(go_episode(set, 10, 1000));  // about a second: still running once locked
  ASSERT_TRUE(job.ok());
  wait_for_record(*store, job->id, is_running, 5s);
  ASSERT_TRUE(runs_jobs(ex, 1));
  {
    WriteLock lock(path);
    ASSERT_TRUE(lock.held());
    for (int i = 0; i < 3000 && ex.running() > 0; ++i) std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(ex.running(), 0);
  ASSERT_EQ(store->get_execution(job->id)->status, JobStatus::kRunning);  // the outcome was refused
  std::this_thread::sleep_for(600ms);  // its lease runs out
  ASSERT_TRUE(ex.submit(go_episode(set, 10, 100)).ok());  // wakes the worker: the oldest first
  const auto rec = wait_for_record(*store, job->id, ended, 30s);
  EXPECT_EQ(rec.status, JobStatus::kSucceeded) << rec.error.value_or("");
  EXPECT_EQ(rec.attempts, 2);
  bool finished = false;
  const std::string text = stream_text(ex, job->id, &finished);
  EXPECT_TRUE(finished);
  EXPECT_NE(text.find("event: started"), std::string::npos) << text;
  EXPECT_NE(text.find("event: succeeded"), std::string::npos) << text;
  EXPECT_EQ(text.find("event: failed"), std::string::npos) << text;
}

// The store of one process (SQLite, in-memory logs): a queued job deleted
// with its verb ends its event stream (failed) once the worker finds the
// queue empty, instead of leaving its readers waiting.
TEST(LocalExecutionsTest, AQueuedJobDeletedWithItsVerbEndsItsStream) {
  auto store = storage::testing::store_backends().front().open("LocalExecutionsDeleted");
  ASSERT_TRUE(store);
  const auto set = add_go_and_open_field(*store);
  ExecutionOptions o;
  o.workers = 1;
  Executions ex(*store, o);
  ASSERT_TRUE(ex.start().ok());
  const auto running = ex.submit(go_episode(set, 400, 1000));
  ASSERT_TRUE(running.ok());
  wait_for_record(*store, running->id, is_running, 5s);
  const auto queued = ex.submit(go_episode(set, 400, 1000));
  ASSERT_TRUE(queued.ok());
  ASSERT_TRUE(store->delete_verb("go").ok());
  bool finished = false;
  const std::string text = stream_text(ex, queued->id, &finished);
  EXPECT_TRUE(finished);
  EXPECT_NE(text.find("event: failed"), std::string::npos) << text;
}

INSTANTIATE_TEST_SUITE_P(Backends, SharedExecutionsTest, ::testing::ValuesIn(storage::testing::store_backends()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace verbd::jobs
