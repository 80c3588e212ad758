// Execution jobs claimed by workers (issue #20), on every store backend:
// the oldest claimable job first, a lease that expires (attempts + 1) unless
// renewed, outcomes refused to a worker that no longer holds its job (one
// outcome per job, even when a worker presumed dead comes back, teaching
// episodes included), cancel requests stored on the row, hand-backs, the
// queue count, concurrent claimers never sharing a job, and the jobs'
// stored events (ids per job, paging, trimming with the kept bound; a
// claim's "started" event stored with the claim).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "storage/sqlite_store.h"
#include "store_backends.h"

namespace verbd::storage {
namespace {

using namespace std::chrono_literals;

class JobClaimsTest : public ::testing::TestWithParam<testing::Backend> {
 protected:
  void SetUp() override {
    std::string tag = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(tag.begin(), tag.end(), '/', '_');
    store_ = GetParam().open(tag);
    if (!store_ && GetParam().name == "sqlite") FAIL() << GetParam().skip_reason;
    if (!store_) GTEST_SKIP() << GetParam().skip_reason;
    ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
    auto s = store_->create_scenario_set("set", "[{}]", 1, std::nullopt);
    ASSERT_TRUE(s.ok()) << s.error().message;
    set_ = s->id;
  }
  void TearDown() override { store_.reset(); }
  std::int64_t job(bool episode = false) {
    auto j = store_->create_execution({"go", set_, 0, R"({"planner":"uct"})", episode});
    EXPECT_TRUE(j.ok()) << j.error().message;
    return j->id;
  }
  ExecutionRecord claim(const std::string& worker, std::chrono::milliseconds lease = 10s) {
    auto c = store_->claim_execution(worker, lease, {});
    EXPECT_TRUE(c.ok()) << c.error().message;
    EXPECT_TRUE(c.ok() && c->has_value());
    return c.ok() && c->has_value() ? **c : ExecutionRecord{};
  }
  bool nothing_to_claim(const std::string& worker) {
    auto c = store_->claim_execution(worker, 10s, {});
    EXPECT_TRUE(c.ok()) << c.error().message;
    return c.ok() && !c->has_value();
  }
  static ExecutionUpdate done(const std::string& worker, JobStatus status = JobStatus::kSucceeded) {
    ExecutionUpdate u{status, R"({"label":"success"})", std::nullopt, 1};
    u.worker = worker;
    return u;
  }

  std::unique_ptr<Store> store_;
  std::int64_t set_ = 0;
};

TEST_P(JobClaimsTest, ClaimsTheOldestFirstAndOnlyItsWorkerStoresTheOutcome) {
  const auto a = job(), b = job();
  auto first = claim("w1");
  EXPECT_EQ(first.id, a);
  EXPECT_EQ(first.status, JobStatus::kRunning);
  EXPECT_EQ(first.worker, "w1");
  EXPECT_EQ(first.attempts, 1);
  EXPECT_TRUE(first.started_at);
  EXPECT_EQ(claim("w2").id, b);
  EXPECT_TRUE(nothing_to_claim("w3"));
  auto wrong = store_->update_execution(a, done("w2"));
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().code, ErrorCode::kConflict);
  EXPECT_EQ(wrong.error().where, "worker");
  auto right = store_->update_execution(a, done("w1"));
  ASSERT_TRUE(right.ok()) << right.error().message;
  EXPECT_EQ(right->status, JobStatus::kSucceeded);
  EXPECT_FALSE(right->worker);
  // Once ended, not even its worker stores a second outcome.
  EXPECT_EQ(store_->update_execution(a, done("w1", JobStatus::kFailed)).error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->get_execution(a)->status, JobStatus::kSucceeded);
}

TEST_P(JobClaimsTest, AnExpiredLeaseIsClaimedAgainAndTheOldWorkerIsRefused) {
  const auto a = job();
  // A lease long enough that the claim's own commit (an fsync) and a slow
  // machine leave the look below inside it.
  EXPECT_EQ(claim("dead", 1000ms).id, a);
  EXPECT_TRUE(nothing_to_claim("w2"));  // leased
  std::this_thread::sleep_for(1500ms);
  auto again = claim("w2");
  EXPECT_EQ(again.id, a);
  EXPECT_EQ(again.attempts, 2);
  EXPECT_EQ(again.worker, "w2");
  // The worker presumed dead comes back: its renewal finds nothing, its outcome is refused.
  auto held = store_->renew_leases("dead", 10s);
  ASSERT_TRUE(held.ok());
  EXPECT_TRUE(held->empty());
  EXPECT_EQ(store_->update_execution(a, done("dead", JobStatus::kFailed)).error().code, ErrorCode::kConflict);
  ASSERT_TRUE(store_->update_execution(a, done("w2")).ok());
  auto rec = store_->get_execution(a);
  EXPECT_EQ(rec->status, JobStatus::kSucceeded);
  EXPECT_EQ(rec->attempts, 2);
}

TEST_P(JobClaimsTest, RenewedLeasesKeepTheJob) {
  const auto a = job(), b = job();
  // Renewed every 0.6 s, a 2 s lease outlasts a renewal slowed by the
  // machine; the four renewals end past the first lease.
  claim("w1", 2000ms);
  claim("w1", 2000ms);
  for (int k = 0; k < 4; ++k) {
    std::this_thread::sleep_for(600ms);
    auto held = store_->renew_leases("w1", 2000ms);
    ASSERT_TRUE(held.ok()) << held.error().message;
    ASSERT_EQ(held->size(), 2u);
    EXPECT_EQ((*held)[0].id, a);
    EXPECT_EQ((*held)[1].id, b);
  }
  EXPECT_TRUE(nothing_to_claim("w2"));  // 2.4 s after the claims, past the first lease
}

TEST_P(JobClaimsTest, CancelEndsAWaitingJobAtOnceAndAsksTheRunningOnesWorker) {
  const auto queued = job(), running = job();
  ASSERT_TRUE(store_->request_cancel(queued).ok());  // the oldest: cancelled before any claim
  EXPECT_EQ(claim("w1").id, running);
  auto c = store_->get_execution(queued);
  EXPECT_EQ(c->status, JobStatus::kCancelled);
  EXPECT_TRUE(c->finished_at);
  auto asked = store_->request_cancel(running);
  ASSERT_TRUE(asked.ok()) << asked.error().message;
  EXPECT_EQ(asked->status, JobStatus::kRunning);
  EXPECT_TRUE(asked->cancel_requested);
  auto polled = store_->cancel_requests("w1");
  ASSERT_TRUE(polled.ok());
  EXPECT_EQ(*polled, std::vector<std::int64_t>{running});
  EXPECT_TRUE(store_->cancel_requests("w2")->empty());
  auto held = store_->renew_leases("w1", 10s);
  ASSERT_EQ(held->size(), 1u);
  EXPECT_TRUE((*held)[0].cancel_requested);
  ASSERT_TRUE(store_->update_execution(running, done("w1", JobStatus::kCancelled)).ok());
  EXPECT_EQ(store_->request_cancel(running).error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->request_cancel(queued).error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->request_cancel(queued + 100).error().code, ErrorCode::kNotFound);
}

TEST_P(JobClaimsTest, AHandedBackJobIsQueuedWithOneMoreAttempt) {
  const auto a = job();
  claim("w1");
  EXPECT_EQ(*store_->count_waiting_executions(), 0);
  ExecutionUpdate back{JobStatus::kQueued, std::nullopt, std::nullopt, std::nullopt};
  back.worker = "w1";
  auto q = store_->update_execution(a, back);
  ASSERT_TRUE(q.ok()) << q.error().message;
  EXPECT_EQ(q->status, JobStatus::kQueued);
  EXPECT_EQ(q->attempts, 2);
  EXPECT_FALSE(q->worker);
  EXPECT_FALSE(q->finished_at);
  EXPECT_EQ(*store_->count_waiting_executions(), 1);
  auto again = claim("w2");
  EXPECT_EQ(again.id, a);
  EXPECT_EQ(again.attempts, 2);  // the hand-back counted it
}

TEST_P(JobClaimsTest, AnInterruptedJobIsClaimedWithOneMoreAttempt) {
  const auto a = job();
  claim("w1");
  ExecutionUpdate stop{JobStatus::kInterrupted, std::nullopt, std::nullopt, std::nullopt};
  stop.worker = "w1";
  ASSERT_TRUE(store_->update_execution(a, stop).ok());
  EXPECT_EQ(*store_->count_waiting_executions(), 1);
  auto again = claim("w2");
  EXPECT_EQ(again.id, a);
  EXPECT_EQ(again.attempts, 2);
}

TEST_P(JobClaimsTest, AnEpisodeOfALostLeaseStoresNoDemonstration) {
  const auto a = job(true);
  claim("dead", 100ms);
  std::this_thread::sleep_for(300ms);
  claim("w2");
  NewDemonstration d;
  d.source = Source::kRobot;
  d.binding = {{"agent", "r"}, {"place", "p"}};
  d.trace_format = "tracks";
  d.trace_json = R"({"tracks":{}})";
  d.relational.length = 2;
  const auto before = store_->get_verb("go")->demonstrations;
  auto refused = store_->finish_episode(a, done("dead"), d);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->get_verb("go")->demonstrations, before);
  auto stored = store_->finish_episode(a, done("w2"), d);
  ASSERT_TRUE(stored.ok()) << stored.error().message;
  EXPECT_TRUE(stored->demonstration_id);
  EXPECT_EQ(store_->get_verb("go")->demonstrations, before + 1);
}

TEST_P(JobClaimsTest, ConcurrentClaimersNeverShareAJob) {
  constexpr int kJobs = 40;
  std::set<std::int64_t> ids;
  for (int k = 0; k < kJobs; ++k) ids.insert(job());
  std::mutex mu;
  std::map<std::int64_t, int> claimed;
  std::vector<std::thread> claimers;
  for (int w = 0; w < 4; ++w) {
    claimers.emplace_back([&, w] {
      const std::string worker = "w" + std::to_string(w);
      for (;;) {
        auto c = store_->claim_execution(worker, 10s, {});
        if (!c.ok() || !c->has_value()) return;
        auto end = store_->update_execution((*c)->id, done(worker));
        std::lock_guard lock(mu);
        claimed[(*c)->id] += end.ok() ? 1 : 100;
      }
    });
  }
  for (auto& t : claimers) t.join();
  ASSERT_EQ(claimed.size(), ids.size());
  for (const auto& [id, n] : claimed) EXPECT_EQ(n, 1) << "job " << id;
}

TEST_P(JobClaimsTest, EventsAreNumberedPerJobPagedAndTrimmed) {
  const auto a = job(), b = job();
  for (int k = 1; k <= 3; ++k) {
    auto id = store_->append_execution_event(a, "progress", "{\"actions\":" + std::to_string(k) + "}");
    ASSERT_TRUE(id.ok()) << id.error().message;
    EXPECT_EQ(*id, k);
  }
  EXPECT_EQ(*store_->append_execution_event(b, "queued", "{}"), 1);
  EXPECT_EQ(store_->append_execution_event(b + 100, "queued", "{}").error().code, ErrorCode::kNotFound);
  auto after1 = store_->execution_events(a, 1, 10);
  ASSERT_TRUE(after1.ok());
  ASSERT_EQ(after1->size(), 2u);
  EXPECT_EQ((*after1)[0].id, 2);
  EXPECT_EQ((*after1)[0].event, "progress");
  EXPECT_EQ((*after1)[1].data, "{\"actions\":3}");
  EXPECT_EQ(store_->execution_events(a, 0, 1)->size(), 1u);
  // Trim: the events of finished jobs past the kept ones go; a running job's stay.
  claim("w1");
  claim("w1");
  ASSERT_TRUE(store_->update_execution(a, done("w1")).ok());
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(store_->update_execution(b, done("w1")).ok());
  const auto c = job();
  ASSERT_TRUE(store_->append_execution_event(c, "queued", "{}").ok());
  auto trimmed = store_->trim_execution_events(1);
  ASSERT_TRUE(trimmed.ok()) << trimmed.error().message;
  EXPECT_EQ(*trimmed, 3);
  EXPECT_TRUE(store_->execution_events(a, 0, 10)->empty());
  EXPECT_EQ(store_->execution_events(b, 0, 10)->size(), 1u);
  EXPECT_EQ(store_->execution_events(c, 0, 10)->size(), 1u);
}

// The "started" event of a claim is stored in the claim's transaction,
// after the job's earlier events, with the data made from the claimed record.
TEST_P(JobClaimsTest, AClaimStoresItsStartedEventWithIt) {
  const auto a = job();
  ASSERT_TRUE(store_->append_execution_event(a, "queued", "{}").ok());
  auto c = store_->claim_execution("w1", 10s, [](const ExecutionRecord& r) {
    return "{\"attempt\":" + std::to_string(r.attempts) + ",\"worker\":\"" + r.worker.value_or("") + "\"}";
  });
  ASSERT_TRUE(c.ok() && c->has_value()) << (c.ok() ? "none" : c.error().message);
  auto events = store_->execution_events(a, 0, 10);
  ASSERT_TRUE(events.ok());
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ((*events)[1].id, 2);
  EXPECT_EQ((*events)[1].event, "started");
  EXPECT_EQ((*events)[1].data, R"({"attempt":1,"worker":"w1"})");
  const auto b = job();
  EXPECT_EQ(claim("w2").id, b);  // a claim without one stores no event
  EXPECT_TRUE(store_->execution_events(b, 0, 10)->empty());
}

// An update that carries an event stores it with the new status in its own
// transaction; a refused one stores neither.
TEST_P(JobClaimsTest, AnUpdateStoresItsStatusEventWithIt) {
  const auto a = job();
  claim("w1");
  auto with_event = [](ExecutionUpdate u) {
    u.event = [](const ExecutionRecord& r) { return "{\"attempts\":" + std::to_string(r.attempts) + "}"; };
    return u;
  };
  ExecutionUpdate back{JobStatus::kQueued, std::nullopt, std::nullopt, std::nullopt};
  back.worker = "w1";
  ASSERT_TRUE(store_->update_execution(a, with_event(back)).ok());
  claim("w2");
  EXPECT_EQ(store_->update_execution(a, with_event(done("w1"))).error().code, ErrorCode::kConflict);
  ASSERT_TRUE(store_->update_execution(a, with_event(done("w2"))).ok());
  auto events = store_->execution_events(a, 0, 10);
  ASSERT_TRUE(events.ok());
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ((*events)[0].event, "queued");
  EXPECT_EQ((*events)[0].data, R"({"attempts":2})");
  EXPECT_EQ((*events)[1].event, "succeeded");
  EXPECT_EQ((*events)[1].id, 2);
}

INSTANTIATE_TEST_SUITE_P(Backends, JobClaimsTest, ::testing::ValuesIn(testing::store_backends()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace verbd::storage
