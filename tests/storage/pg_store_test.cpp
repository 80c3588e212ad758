// PgStore on a real PostgreSQL (VERBD_TEST_POSTGRES; skipped when unset):
// migrations, CRUD and pages, idempotency, and what several processes on
// one database need — counters and model versions that two store
// instances (two "processes") never both take, and the cross-instance
// bound on seeing another's change (generations and the training listener).
#include <libpq-fe.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "storage/open_store.h"
#include "storage/pg_db.h"
#include "storage/pg_store.h"
#include "storage/store_fixture.h"
#include "support/pg_test_db.h"

namespace verbd::storage::testing {
namespace {

using namespace std::chrono_literals;

// The bound on seeing another process's change (storage/pg_store.h: about
// one poll interval, 250 ms; usually milliseconds through NOTIFY).
constexpr auto kCrossProcessBound = 1s;

// StoreTest's small demonstrations (tests/storage/store_fixture.h).
struct Demos : StoreTest {
  using StoreTest::demo;
};

ExecutionUpdate update(JobStatus status, std::optional<std::string> result = std::nullopt,
                       std::optional<std::int64_t> model_version = std::nullopt) {
  return ExecutionUpdate{status, std::move(result), std::nullopt, model_version};
}

NewExecution job(const std::string& verb, std::int64_t set, std::int32_t index, bool episode = false) {
  return NewExecution{verb, set, index, "{}", episode, std::nullopt};
}

ExecutionFilter filter(std::optional<std::string> verb, std::optional<JobStatus> status, std::optional<bool> episode,
                       Page page) {
  return ExecutionFilter{std::move(verb), status, episode, page};
}

PgOptions options_for(const std::string& uri) {
  PgOptions o;
  o.uri = uri;
  return o;
}

class PgStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    auto uri = verbd::testing::fresh_pg_database(info->name());
    if (!uri) GTEST_SKIP() << "VERBD_TEST_POSTGRES is not set";
    uri_ = *uri;
  }
  std::unique_ptr<PgStore> open(PgOptions options = {}) {
    options.uri = uri_;
    auto s = PgStore::open(options);
    EXPECT_TRUE(s.ok()) << s.error().message;
    return s.ok() ? std::move(s).value() : nullptr;
  }
  // Runs SQL on the database with a plain connection; the first value of its first row.
  std::string sql(const std::string& text) {
    PGconn* c = PQconnectdb(uri_.c_str());
    PGresult* r = PQexec(c, text.c_str());
    EXPECT_TRUE(PQresultStatus(r) == PGRES_TUPLES_OK || PQresultStatus(r) == PGRES_COMMAND_OK)
        << text << ": " << PQresultErrorMessage(r);
    std::string out = PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) > 0 ? PQgetvalue(r, 0, 0) : "";
    PQclear(r);
    PQfinish(c);
    return out;
  }
  static NewDemonstration demo(std::optional<Label> label, int n, const std::string& obj = "r2") {
    return Demos::demo(label, n, obj);
  }
  // Waits up to `bound` for `done`; how long it took, or nullopt when it never did.
  template <typename F>
  static std::optional<std::chrono::milliseconds> within(std::chrono::milliseconds bound, F done) {
    const auto start = std::chrono::steady_clock::now();
    while (!done()) {
      if (std::chrono::steady_clock::now() - start > bound) return std::nullopt;
      std::this_thread::sleep_for(2ms);
    }
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start);
  }

  std::string uri_;
};

TEST_F(PgStoreTest, TwoProcessesOpeningAFreshDatabaseTogetherMigrateItOnce) {
  std::vector<std::unique_ptr<PgStore>> stores(4);
  std::vector<std::thread> openers;
  for (auto& s : stores) openers.emplace_back([&] { s = open(); });
  for (auto& t : openers) t.join();
  for (const auto& s : stores) ASSERT_NE(s, nullptr);
  EXPECT_EQ(sql("SELECT count(*) FROM schema_version"), std::to_string(kPgSchemaVersion));
  EXPECT_TRUE(stores[0]->ping().ok());
  auto st = stores[1]->stats();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st->schema_version, kPgSchemaVersion);
}

TEST_F(PgStoreTest, ANewerSchemaIsRefusedAndPingFails) {
  auto s = open();
  ASSERT_NE(s, nullptr);
  sql("INSERT INTO schema_version(version, applied_at) VALUES (" + std::to_string(kPgSchemaVersion + 1) + ", 'x')");
  EXPECT_EQ(s->ping().error().code, ErrorCode::kUnavailable);
  auto again = PgStore::open(options_for(uri_));
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, ErrorCode::kInvalid);
  EXPECT_NE(again.error().message.find("newer than this verbd knows"), std::string::npos) << again.error().message;
}

TEST_F(PgStoreTest, SomeoneElsesDatabaseIsRefused) {
  sql("CREATE TABLE theirs (x int)");
  auto s = PgStore::open(options_for(uri_));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalid);
  EXPECT_EQ(sql("SELECT to_regclass('verbs') IS NULL"), "t");  // nothing was created
}

TEST_F(PgStoreTest, AnUnreachableServerIsUnavailable) {
  auto s = open_store("postgresql://verbd@127.0.0.1:1/none?connect_timeout=2", {});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kUnavailable);
}

TEST_F(PgStoreTest, OpenStorePicksTheBackendFromTheUrl) {
  EXPECT_TRUE(is_postgres_url("postgresql://u@h/db"));
  EXPECT_TRUE(is_postgres_url("postgres://u@h/db"));
  EXPECT_FALSE(is_postgres_url("./verbd.db"));
  EXPECT_FALSE(is_postgres_url("postgresql.db"));
  EXPECT_EQ(redacted_db("postgresql://u:secret@h/db?password=x&sslmode=require"),
            "postgresql://u:***@h/db?password=***&sslmode=require");
  auto s = open_store(uri_, {});
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_NE(dynamic_cast<PgStore*>(s->get()), nullptr);
}

// libpq passes text parameters as C strings: text with a NUL would be cut
// there ("push\0x" naming verb "push"), so the store refuses it instead.
TEST_F(PgStoreTest, TextHoldingANulIsRefusedNotCutShort) {
  auto s = open();
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->create_verb("push", {"agent"}, std::nullopt).ok());
  const std::string nul("push\0x", 6);
  EXPECT_EQ(s->create_verb(nul, {"agent"}, std::nullopt).error().code, ErrorCode::kInvalid);
  EXPECT_EQ(s->delete_verb(nul).error().code, ErrorCode::kInvalid);
  EXPECT_TRUE(s->get_verb("push").ok());  // not deleted
  // Inside JSON text (a binding, a trace) a NUL is escaped, \u0000, and kept whole.
  auto added = s->add_demonstration("push", demo(Label::kSuccess, 2, nul), std::nullopt);
  ASSERT_TRUE(added.ok()) << added.error().message;
  auto back = s->get_demonstration(added->id, true);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->binding, demo(Label::kSuccess, 2, nul).binding);
}

// A transaction whose body fails with a serialization failure or a deadlock
// runs again (the ROLLBACK after it must not hide its SQLSTATE); any other
// error is returned at once.
TEST_F(PgStoreTest, ATransactionThatLostARaceRunsAgain) {
  PgPool pool(uri_, 2, 1s);
  for (const std::string state : {"40001", "40P01"}) {
    int runs = 0;
    auto out = pool.transaction<Result<int>>(
        "BEGIN",
        [&](PgConn& c) -> Result<int> {
          if (++runs == 1) {
            auto q = c.query("DO $$ BEGIN RAISE EXCEPTION 'lost a race' USING ERRCODE = '" + state + "'; END $$");
            if (!q) return q.error();
          }
          return runs;
        },
        [](PgConn&, const Result<int>&) {});
    ASSERT_TRUE(out.ok()) << state << ": " << out.error().message;
    EXPECT_EQ(*out, 2) << state;
  }
  int runs = 0;
  auto other = pool.transaction<Result<int>>(
      "BEGIN",
      [&](PgConn& c) -> Result<int> {
        ++runs;
        auto q = c.query("SELECT 1 / 0");
        if (!q) return q.error();
        return 0;
      },
      [](PgConn&, const Result<int>&) {});
  EXPECT_FALSE(other.ok());
  EXPECT_EQ(runs, 1);
}

// A process that hangs (or is stopped) inside a transaction holds its row
// locks: the server ends such a session after a minute, so that the other
// processes go on.
TEST_F(PgStoreTest, EveryConnectionBoundsAnIdleTransaction) {
  auto c = PgConn::connect(uri_);
  ASSERT_TRUE(c.ok()) << c.error().message;
  auto q = (*c)->query("SHOW idle_in_transaction_session_timeout");
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->text(0, 0), "1min");
}

// A process that died between a COMMIT and the bump of the generations
// after it (here: a change made behind the store's back) left a change no
// other process looks at; the next process to start bumps both, for it.
TEST_F(PgStoreTest, AStartingProcessBumpsTheGenerationsForOneThatDiedBeforeItsBump) {
  auto a = open();
  ASSERT_NE(a, nullptr);
  const auto gen = a->generation(), models_gen = a->models_generation();
  sql("INSERT INTO verbs(name, roles, created_at) VALUES ('orphan', '[\"agent\"]', 'x')");
  std::this_thread::sleep_for(300ms);  // a poll of a's watcher: nothing moved
  EXPECT_EQ(a->generation(), gen);
  auto b = open();
  ASSERT_NE(b, nullptr);
  EXPECT_TRUE(within(kCrossProcessBound, [&] { return a->generation() > gen; }));
  EXPECT_TRUE(within(kCrossProcessBound, [&] { return a->models_generation() > models_gen; }));
  EXPECT_TRUE(a->get_verb("orphan").ok());
}

TEST_F(PgStoreTest, VerbsAndDemonstrationsRoundTripWithPages) {
  auto s = open();
  ASSERT_NE(s, nullptr);
  auto go = s->create_verb("go", {"agent"}, std::nullopt);
  ASSERT_TRUE(go.ok()) << go.error().message;
  EXPECT_EQ(s->create_verb("go", {"agent"}, std::nullopt).error().code, ErrorCode::kConflict);
  ASSERT_TRUE(s->create_verb("b", {"agent"}, std::nullopt).ok());
  ASSERT_TRUE(s->create_verb("a'; DROP TABLE verbs; --", {"agent"}, std::nullopt).ok());  // text is a parameter
  auto all = s->list_verbs();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].name, "a'; DROP TABLE verbs; --");  // by name, bytewise
  auto p1 = s->list_verbs(Page{2, 0});
  ASSERT_TRUE(p1.ok());
  ASSERT_EQ(p1->items.size(), 2u);
  ASSERT_TRUE(p1->next_after_id);
  auto p2 = s->list_verbs(Page{2, *p1->next_after_id});
  ASSERT_EQ(p2->items.size(), 1u);
  EXPECT_FALSE(p2->next_after_id);

  auto d1 = s->add_demonstration("go", demo(Label::kSuccess, 5), std::nullopt);
  ASSERT_TRUE(d1.ok()) << d1.error().message;
  EXPECT_EQ(d1->change, 1);
  ASSERT_TRUE(s->add_demonstration("go", demo(Label::kViolation, 3), std::nullopt).ok());
  ASSERT_TRUE(s->add_demonstration("go", demo(std::nullopt, 2), std::nullopt).ok());
  EXPECT_EQ(s->add_demonstration("nope", demo(std::nullopt, 2), std::nullopt).error().code, ErrorCode::kNotFound);
  auto bad = demo(std::nullopt, 2);
  bad.binding = {{"pilot", "x"}};
  EXPECT_EQ(s->add_demonstration("go", bad, std::nullopt).error().code, ErrorCode::kInvalid);

  auto v = s->get_verb("go");
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->demonstrations, 3);
  EXPECT_EQ(v->labels.success, 1);
  EXPECT_EQ(v->labels.violation, 1);
  EXPECT_EQ(v->labels.unlabelled, 1);
  EXPECT_EQ(v->changes, 2);
  EXPECT_EQ(s->find_verb("go")->demonstrations, 0);  // uncounted
  EXPECT_EQ(s->get_verb_by_id(v->id)->name, "go");

  auto full = s->get_demonstration(d1->id, true);
  ASSERT_TRUE(full.ok());
  ASSERT_TRUE(full->relational);
  EXPECT_EQ(full->relational->fluents.size(), 5u);
  EXPECT_EQ(full->relational->length, 7);
  EXPECT_EQ(full->steps, 7);

  auto page = s->list_demonstrations("go", Page{2, 0}, {});
  ASSERT_TRUE(page.ok());
  EXPECT_EQ(page->items.size(), 2u);
  EXPECT_TRUE(page->next_after_id);
  auto violations = s->list_demonstrations("go", Page{50, 0}, {Label::kViolation, false, std::nullopt});
  ASSERT_EQ(violations->items.size(), 1u);
  auto unlabelled = s->list_demonstrations("go", Page{50, 0}, {std::nullopt, true, Source::kTeacher});
  ASSERT_EQ(unlabelled->items.size(), 1u);
  EXPECT_FALSE(unlabelled->items[0].label);

  // Relabels count only moves into, out of or between success and violation.
  auto u = unlabelled->items[0].id;
  EXPECT_EQ(s->set_label(u, Label::kNeither)->change, 0);
  EXPECT_EQ(s->get_verb("go")->changes, 2);
  EXPECT_EQ(s->set_label(u, Label::kSuccess)->change, 3);
  EXPECT_EQ(*s->delete_demonstration(u), 4);
  EXPECT_EQ(s->get_demonstration(u, false).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(s->delete_demonstration(u).error().code, ErrorCode::kNotFound);
  auto delta = s->training_delta(v->id, 2);
  ASSERT_TRUE(delta.ok());
  EXPECT_FALSE(delta->full);
  EXPECT_EQ(delta->removed, std::vector<std::int64_t>{u});

  ASSERT_TRUE(s->delete_verb("go").ok());
  EXPECT_EQ(s->delete_verb("go").error().code, ErrorCode::kNotFound);
  EXPECT_EQ(s->get_demonstration(d1->id, false).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(s->stats()->verbs, 2);
}

TEST_F(PgStoreTest, AnIdempotencyKeyReplaysAcrossProcesses) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  IdempotencyKey key{"k-1", "POST /v1/verbs abc"};
  auto first = a->create_verb("go", {"agent"}, key);
  ASSERT_TRUE(first.ok());
  // Another process, another body under the same key: a replay, nothing created.
  EXPECT_EQ(b->create_verb("went", {"agent"}, key).error().code, ErrorCode::kReplay);
  EXPECT_EQ(b->get_verb("went").error().code, ErrorCode::kNotFound);
  auto rec = b->find_idempotency("k-1");
  ASSERT_TRUE(rec.ok());
  ASSERT_TRUE(*rec);
  EXPECT_EQ((*rec)->fingerprint, "POST /v1/verbs abc");
  EXPECT_EQ((*rec)->kind, "verb");
  EXPECT_EQ((*rec)->ids, std::vector<std::int64_t>{first->id});
  EXPECT_FALSE(*b->find_idempotency("k-2"));
  // A replayed import stores nothing either.
  IdempotencyKey imp{"k-3", "import"};
  ASSERT_TRUE(a->add_demonstrations("go", {demo(Label::kSuccess, 2), demo(Label::kSuccess, 3)}, imp).ok());
  EXPECT_EQ(b->add_demonstrations("go", {demo(Label::kSuccess, 2)}, imp).error().code, ErrorCode::kReplay);
  EXPECT_EQ(b->get_verb("go")->demonstrations, 2);
  EXPECT_EQ(b->get_verb("go")->changes, 1);

  // An expired record is forgotten and its key may be used again.
  PgOptions short_ttl;
  short_ttl.idempotency_ttl = 1ms;
  auto c = open(short_ttl);
  std::this_thread::sleep_for(5ms);
  EXPECT_FALSE(*c->find_idempotency("k-1"));
  EXPECT_TRUE(c->create_verb("again", {"agent"}, key).ok());
}

TEST_F(PgStoreTest, ConcurrentWritersOfTwoProcessesNeverShareACounterValue) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  ASSERT_TRUE(a->create_verb("go", {"agent"}, std::nullopt).ok());
  constexpr int kThreads = 8, kEach = 15;
  std::mutex mu;
  std::vector<std::int64_t> changes;
  std::atomic<int> failures{0};
  std::vector<std::thread> writers;
  for (int t = 0; t < kThreads; ++t) {
    writers.emplace_back([&, t] {
      PgStore& s = t % 2 == 0 ? *a : *b;
      for (int i = 0; i < kEach; ++i) {
        auto d = s.add_demonstration("go", demo(Label::kSuccess, 2), std::nullopt);
        if (!d) {
          ++failures;
          continue;
        }
        std::lock_guard lock(mu);
        changes.push_back(d->change);
      }
    });
  }
  for (auto& w : writers) w.join();
  EXPECT_EQ(failures.load(), 0);
  const std::set<std::int64_t> distinct(changes.begin(), changes.end());
  EXPECT_EQ(distinct.size(), static_cast<std::size_t>(kThreads * kEach));
  EXPECT_EQ(*distinct.begin(), 1);
  EXPECT_EQ(*distinct.rbegin(), kThreads * kEach);
  EXPECT_EQ(b->get_verb("go")->changes, kThreads * kEach);
  EXPECT_EQ(a->get_verb("go")->demonstrations, kThreads * kEach);

  // Two processes creating one verb at once: exactly one succeeds.
  std::atomic<int> created{0}, conflicts{0};
  std::vector<std::thread> creators;
  for (int t = 0; t < 6; ++t) {
    creators.emplace_back([&, t] {
      auto r = (t % 2 == 0 ? *a : *b).create_verb("once", {"agent"}, std::nullopt);
      if (r) ++created;
      else if (r.error().code == ErrorCode::kConflict) ++conflicts;
    });
  }
  for (auto& c : creators) c.join();
  EXPECT_EQ(created.load(), 1);
  EXPECT_EQ(conflicts.load(), 5);
}

TEST_F(PgStoreTest, WriteModelsRefusesStaleAndConcurrentBuilds) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  auto v = a->create_verb("go", {"agent"}, std::nullopt);
  auto d1 = a->add_demonstration("go", demo(Label::kSuccess, 2), std::nullopt);
  auto d2 = a->add_demonstration("go", demo(Label::kSuccess, 3), std::nullopt);
  ASSERT_TRUE(v && d1 && d2);
  const std::vector<ModelUpdate> both{{ModelKind::kSignature, "{\"v\":1}", {d2->id, d1->id}}};
  EXPECT_EQ(a->write_models(v->id, 3, both).error().code, ErrorCode::kConflict);  // beyond the counter
  auto w = a->write_models(v->id, 2, both);
  ASSERT_TRUE(w.ok()) << w.error().message;
  ASSERT_EQ(w->size(), 1u);
  EXPECT_EQ((*w)[0].version, 1);
  EXPECT_EQ(b->get_model("go", ModelKind::kSignature)->trained_on, (std::vector<std::int64_t>{d1->id, d2->id}));
  EXPECT_EQ(b->write_models(v->id, 1, both).error().code, ErrorCode::kConflict);  // stale
  // The same set again keeps the version.
  EXPECT_EQ((*b->write_models(v->id, 2, both))[0].version, 1);

  // Two processes building the same change at once: one stores version 2,
  // the other is refused (its read of the model changed).
  auto d3 = a->add_demonstration("go", demo(Label::kSuccess, 4), std::nullopt);
  ASSERT_TRUE(d3.ok());
  const std::vector<ModelUpdate> three{{ModelKind::kSignature, "{\"v\":2}", {d1->id, d2->id, d3->id}}};
  std::atomic<int> stored{0}, refused{0};
  for (int round = 0; round < 1; ++round) {
    std::vector<std::thread> builders;
    for (int t = 0; t < 4; ++t) {
      builders.emplace_back([&, t] {
        auto r = (t % 2 == 0 ? *a : *b).write_models(v->id, 3, three);
        if (r) ++stored;
        else if (r.error().code == ErrorCode::kConflict) ++refused;
      });
    }
    for (auto& t : builders) t.join();
  }
  EXPECT_EQ(stored.load() + refused.load(), 4);
  EXPECT_GE(stored.load(), 1);
  auto versions = a->list_model_versions("go", ModelKind::kSignature, Page{50, 0});
  ASSERT_TRUE(versions.ok());
  ASSERT_EQ(versions->items.size(), 2u);  // never a version stored twice
  EXPECT_EQ(versions->items[1].version, 2);
  EXPECT_EQ(versions->items[1].added, std::vector<std::int64_t>{d3->id});
  EXPECT_EQ(versions->items[1].trained_through, 3);

  // Nothing left to train on: the model goes, its history stays, and the next continues it.
  ASSERT_TRUE(a->write_models(v->id, 3, {{ModelKind::kSignature, std::nullopt, {}}}).ok());
  EXPECT_EQ(a->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
  EXPECT_EQ((*a->write_models(v->id, 3, three))[0].version, 3);
  EXPECT_EQ(a->model_versions(v->id)->at(ModelKind::kSignature), 3);
  EXPECT_EQ(b->verb_models(v->id)->at(0).trained_on.size(), 3u);
  EXPECT_EQ(b->list_models(ModelKind::kSignature)->size(), 1u);
}

TEST_F(PgStoreTest, ExecutionsAreStoredUpdatedAndRequeued) {
  auto s = open();
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->create_verb("go", {"agent"}, std::nullopt).ok());
  auto set = s->create_scenario_set("two", "[{},{}]", 2, std::nullopt);
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(s->get_scenario_set(set->id, true)->scenarios_json, "[{},{}]");
  EXPECT_EQ(s->list_scenario_sets(Page{50, 0})->items.size(), 1u);
  EXPECT_EQ(s->create_execution(job("go", set->id, 2)).error().code, ErrorCode::kInvalid);
  EXPECT_EQ(s->create_execution(job("go", set->id + 1, 0)).error().code, ErrorCode::kNotFound);
  auto e1 = s->create_execution(job("go", set->id, 0));
  auto e2 = s->create_execution(job("go", set->id, 1, true));
  ASSERT_TRUE(e1 && e2);
  EXPECT_EQ(e1->status, JobStatus::kQueued);
  const auto gen = s->generation();
  ASSERT_TRUE(s->update_execution(e1->id, update(JobStatus::kRunning)).ok());
  EXPECT_EQ(s->generation(), gen);  // job writes do not move it
  auto done = s->update_execution(e1->id, update(JobStatus::kSucceeded, "{\"label\":\"success\"}", 4));
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->model_version, 4);
  EXPECT_TRUE(done->finished_at);
  ASSERT_TRUE(s->update_execution(e2->id, update(JobStatus::kRunning)).ok());
  EXPECT_EQ(s->update_execution(e2->id + 100, update(JobStatus::kRunning)).error().code, ErrorCode::kNotFound);

  auto requeued = s->requeue_executions();
  ASSERT_TRUE(requeued.ok());
  EXPECT_EQ(*requeued, std::vector<std::int64_t>{e2->id});
  auto again = s->get_execution(e2->id);
  EXPECT_EQ(again->status, JobStatus::kQueued);
  EXPECT_EQ(again->attempts, 2);
  EXPECT_FALSE(again->started_at);

  // An episode's robot trace is stored once, however often it finishes.
  ASSERT_TRUE(s->update_execution(e2->id, update(JobStatus::kRunning)).ok());
  EXPECT_EQ(s->finish_episode(e1->id, update(JobStatus::kSucceeded), demo(std::nullopt, 2)).error().code,
            ErrorCode::kInvalid);
  auto ep = s->finish_episode(e2->id, update(JobStatus::kSucceeded, "{}"), demo(std::nullopt, 2));
  ASSERT_TRUE(ep.ok()) << ep.error().message;
  ASSERT_TRUE(ep->demonstration_id);
  auto ep2 = s->finish_episode(e2->id, update(JobStatus::kSucceeded, "{}"), demo(std::nullopt, 2));
  EXPECT_EQ(ep2->demonstration_id, ep->demonstration_id);
  EXPECT_EQ(s->get_verb("go")->demonstrations, 1);
  EXPECT_GT(s->generation(), gen);

  auto episodes = s->list_executions(filter(std::string("go"), std::nullopt, true, Page{50, 0}));
  ASSERT_EQ(episodes->items.size(), 1u);
  auto succeeded = s->list_executions(filter(std::nullopt, JobStatus::kSucceeded, std::nullopt, Page{1, 0}));
  ASSERT_EQ(succeeded->items.size(), 1u);
  EXPECT_TRUE(succeeded->next_after_id);
  auto st = s->stats();
  for (const auto& [status, n] : st->executions) {
    EXPECT_EQ(n, status == JobStatus::kSucceeded ? 2 : 0) << job_status_name(status);
  }
}

TEST_F(PgStoreTest, AnotherProcessSeesAModelWithinTheBound) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  std::mutex mu;
  std::vector<std::pair<std::int64_t, std::int64_t>> heard_b;
  b->set_training_listener([&](std::int64_t verb, std::int64_t change) {
    std::lock_guard lock(mu);
    heard_b.emplace_back(verb, change);
  });
  auto heard = [&](std::size_t n) {
    std::lock_guard lock(mu);
    return heard_b.size() >= n;
  };

  auto models_b = b->models_generation();
  auto v = a->create_verb("go", {"agent"}, std::nullopt);
  ASSERT_TRUE(v.ok());
  auto seen = within(kCrossProcessBound, [&] { return b->models_generation() > models_b; });
  ASSERT_TRUE(seen) << "B never saw A's new verb";
  std::cout << "B saw A's verb after " << seen->count() << " ms\n";

  // A labelled upload through A: B's listener hears of the verb's change.
  const auto gen_b = b->generation();
  models_b = b->models_generation();
  auto d = a->add_demonstration("go", demo(Label::kSuccess, 2), std::nullopt);
  ASSERT_TRUE(d.ok());
  auto told = within(kCrossProcessBound, [&] { return heard(1); });
  ASSERT_TRUE(told) << "B's listener never heard of A's change";
  std::cout << "B's listener heard after " << told->count() << " ms\n";
  {
    std::lock_guard lock(mu);
    EXPECT_EQ(heard_b[0], std::make_pair(v->id, std::int64_t{1}));
  }
  EXPECT_TRUE(within(kCrossProcessBound, [&] { return b->generation() > gen_b; }));
  EXPECT_EQ(b->models_generation(), models_b);  // an upload is not a model change

  // A model trained through A: B's models_generation moves, and B reads it.
  ASSERT_TRUE(a->write_models(v->id, 1, {{ModelKind::kSignature, "{}", {d->id}}}).ok());
  seen = within(kCrossProcessBound, [&] { return b->models_generation() > models_b; });
  ASSERT_TRUE(seen) << "B never saw A's model";
  std::cout << "B saw A's model after " << seen->count() << " ms\n";
  EXPECT_EQ(b->get_model("go", ModelKind::kSignature)->version, 1);
  // A change whose NOTIFY never came (the sequence moved alone): the poll
  // finds it within the bound.
  models_b = b->models_generation();
  sql("SELECT nextval('verbd_models_generation')");
  seen = within(kCrossProcessBound, [&] { return b->models_generation() > models_b; });
  ASSERT_TRUE(seen) << "B's poll never saw the sequence move";
  std::cout << "B's poll saw the sequence after " << seen->count() << " ms\n";
  // B heard of the one bump only: write_models bumps no counter.
  std::this_thread::sleep_for(300ms);
  std::lock_guard lock(mu);
  EXPECT_EQ(heard_b.size(), 1u);
}

TEST_F(PgStoreTest, ConnectionsTheServerClosedAreReplacedAndNothingIsMissed) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  auto v = a->create_verb("go", {"agent"}, std::nullopt);
  ASSERT_TRUE(v.ok());
  std::mutex mu;
  std::set<std::int64_t> heard_b;
  b->set_training_listener([&](std::int64_t, std::int64_t change) {
    std::lock_guard lock(mu);
    heard_b.insert(change);
  });
  // The server closes every connection of both stores (an operator, a
  // restart, an idle timeout): pooled ones and the watchers'.
  sql("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = current_database() "
      "AND pid <> pg_backend_pid()");
  // The next calls reconnect instead of failing.
  auto d = a->add_demonstration("go", demo(Label::kSuccess, 2), std::nullopt);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(b->get_verb("go")->changes, 1);
  // B's watcher missed nothing: it hears of A's change, by NOTIFY once it
  // listens again or from the backlog it reads when it comes back.
  EXPECT_TRUE(within(kCrossProcessBound + 500ms, [&] {
    std::lock_guard lock(mu);
    return heard_b.count(1) == 1;
  }));
}

TEST_F(PgStoreTest, ALargeImportIsStoredInOrderAndAFailingOneStoresNothing) {
  auto s = open();
  ASSERT_NE(s, nullptr);
  ASSERT_TRUE(s->create_verb("go", {"agent"}, std::nullopt).ok());
  // More than one pipeline chunk (128 statements).
  std::vector<NewDemonstration> demos;
  for (int i = 0; i < 300; ++i) demos.push_back(demo(i % 3 == 0 ? std::optional(Label::kSuccess) : std::nullopt, 1 + i % 7));
  auto added = s->add_demonstrations("go", demos, std::nullopt);
  ASSERT_TRUE(added.ok()) << added.error().message;
  ASSERT_EQ(added->ids.size(), 300u);
  EXPECT_TRUE(std::is_sorted(added->ids.begin(), added->ids.end()));
  EXPECT_EQ(added->change, 1);
  EXPECT_EQ(s->get_demonstration(added->ids[299], true)->relational->fluents.size(), 299u % 7 + 1);
  EXPECT_EQ(s->get_verb("go")->labels.success, 100);

  // The database refuses one row in the middle (text that is not UTF-8,
  // which the API never hands in): the whole import fails, nothing of it
  // stays, and the connection serves the next write.
  demos[200].trace_json = "{\"x\": \"\xff\"}";
  auto failed = s->add_demonstrations("go", demos, std::nullopt);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::kInternal);
  EXPECT_EQ(s->get_verb("go")->demonstrations, 300);
  EXPECT_EQ(s->get_verb("go")->changes, 1);
  demos[200].trace_json = "{}";
  EXPECT_TRUE(s->add_demonstrations("go", demos, std::nullopt).ok());
  EXPECT_EQ(s->get_verb("go")->demonstrations, 600);
}

TEST_F(PgStoreTest, ApiKeysAreReplacedAsOneSet) {
  auto a = open();
  auto b = open();
  ASSERT_TRUE(a && b);
  const std::vector<ApiKey> keys{{"ci", std::string(64, 'a'), true}, {"ro", std::string(64, 'b'), false}};
  std::thread t1([&] { EXPECT_TRUE(a->replace_api_keys(keys).ok()); });
  std::thread t2([&] { EXPECT_TRUE(b->replace_api_keys(keys).ok()); });
  t1.join();
  t2.join();
  EXPECT_EQ(sql("SELECT count(*) FROM api_keys"), "2");
  EXPECT_EQ(a->replace_api_keys({{"x", "h", true}, {"y", "h", false}}).error().code, ErrorCode::kInvalid);
  EXPECT_EQ(sql("SELECT count(*) FROM api_keys"), "2");  // rolled back
}

}  // namespace
}  // namespace verbd::storage::testing
