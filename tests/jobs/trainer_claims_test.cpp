// Trainers of several processes on one database (issue #20), as two store
// instances on one database (a SQLite file, or PostgreSQL with
// VERBD_TEST_POSTGRES), each with its own Trainer: a verb is
// built once per change (every training of a kind stored a new version: no
// build was done twice and lost), a waiter in one process sees a build
// finished in the other, and a builder that died holding the claim loses it
// when its lease runs out, after which another process builds.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "server/jobs/trainer.h"
#include "storage/store_fixture.h"
#include "support/two_processes.h"

namespace verbd::jobs {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Demos : storage::testing::StoreTest {
  using StoreTest::demo;
};

class TrainerClaimsTest : public verbd::testing::TwoStoresTest {
 protected:
  void SetUp() override {
    TwoStoresTest::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    store_ = TwoStoresTest::a_.get();
    other_ = TwoStoresTest::b_.get();
    auto v = store_->create_verb("go", {"agent"}, std::nullopt);
    ASSERT_TRUE(v.ok());
    verb_ = v->id;
  }
  void TearDown() override {
    ta_.reset();  // the trainers before the stores they borrow
    tb_.reset();
    TwoStoresTest::TearDown();
  }
  static std::unique_ptr<Trainer> trainer(storage::Store& store, const std::string& owner) {
    TrainerOptions o;
    o.retry_backoff = milliseconds(20);
    o.owner = owner;
    o.poll_interval = milliseconds(50);
    o.claim_lease = milliseconds(3000);
    auto t = std::make_unique<Trainer>(store, o);
    EXPECT_TRUE(t->start().ok());
    return t;
  }
  void start() {
    ta_ = trainer(*store_, "process-a");
    tb_ = trainer(*other_, "process-b");
  }
  std::int64_t add(storage::Store& store, Label label, int n, const std::string& obj) {
    auto r = store.add_demonstration("go", Demos::demo(label, n, obj), std::nullopt);
    EXPECT_TRUE(r.ok()) << r.error().message;
    return r.ok() ? r->change : 0;
  }
  // Times both trainers trained `kind`, and versions the store holds of it.
  std::uint64_t trainings(ModelKind kind) const {
    std::uint64_t n = 0;
    for (const Trainer* t : {ta_.get(), tb_.get()}) {
      const auto s = t->stats();
      if (auto it = s.seconds.find(kind); it != s.seconds.end()) n += it->second.count;
    }
    return n;
  }
  std::int64_t versions(ModelKind kind) {
    auto page = store_->list_model_versions("go", kind, {1000, 0});
    EXPECT_TRUE(page.ok());
    return page.ok() ? static_cast<std::int64_t>(page->items.size()) : -1;
  }
  void expect_each_training_stored() {
    for (ModelKind kind : {ModelKind::kSignature, ModelKind::kVfsmPositive, ModelKind::kVfsmNegative}) {
      EXPECT_EQ(trainings(kind), static_cast<std::uint64_t>(versions(kind))) << model_kind_name(kind);
    }
  }

  storage::Store* store_ = nullptr;  // the first process's store
  storage::Store* other_ = nullptr;  // the second process's, on the same database
  std::unique_ptr<Trainer> ta_, tb_;  // trainer of store_ and of other_
  std::int64_t verb_ = 0;
};

TEST_P(TrainerClaimsTest, WritesThroughBothProcessesBuildEachChangeOnce) {
  start();
  const auto deadline = [] { return Clock::now() + std::chrono::seconds(60); };
  const char* objects[] = {"a", "b", "c", "d"};
  for (int round = 0; round < 8; ++round) {
    // One write through each process at once: both trainers hear of a
    // change of the same verb and race for its claim.
    std::int64_t change_a = 0, change_b = 0;
    std::thread ta([&] { change_a = add(*store_, Label::kSuccess, 2 + round % 3, objects[round % 4]); });
    std::thread tb([&] {
      change_b = add(*other_, round % 3 == 2 ? Label::kViolation : Label::kSuccess, 3, objects[(round + 1) % 4]);
    });
    ta.join();
    tb.join();
    const std::int64_t change = std::max(change_a, change_b);
    // Either process's waiter sees the models include both writes, whoever built them.
    ASSERT_TRUE(ta_->wait(verb_, change, deadline())) << "round " << round;
    ASSERT_TRUE(tb_->wait(verb_, change, deadline())) << "round " << round;
    EXPECT_GE(store_->get_verb_by_id(verb_)->trained_through, change);
  }
  expect_each_training_stored();
  EXPECT_EQ(ta_->stats().builds_failed + tb_->stats().builds_failed, 0u)
      << "a build lost to the other process (kConflict): " << ta_->stats().last_error.value_or("")
      << tb_->stats().last_error.value_or("");
}

TEST_P(TrainerClaimsTest, AWaiterSeesABuildFinishedInTheOtherProcess) {
  start();
  const std::int64_t change = add(*store_, Label::kSuccess, 3, "a");
  ASSERT_TRUE(ta_->wait(verb_, change, Clock::now() + std::chrono::seconds(60)));
  const auto t0 = Clock::now();
  ASSERT_TRUE(tb_->wait(verb_, change, Clock::now() + std::chrono::seconds(10)));
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(5));
  // Built once, by either (on PostgreSQL b hears of a's write too and may
  // win the claim): the other read what was stored.
  for (ModelKind kind : {ModelKind::kSignature, ModelKind::kVfsmPositive, ModelKind::kVfsmNegative}) {
    EXPECT_EQ(trainings(kind), 1u) << model_kind_name(kind);
  }
  expect_each_training_stored();
}

TEST_P(TrainerClaimsTest, AHeldClaimKeepsBothTrainersOffTheVerbUntilReleased) {
  // A third process holds the verb (it is building it).
  auto held = store_->claim_training(verb_, "process-c", milliseconds(60000));
  ASSERT_TRUE(held.ok() && held->granted);
  start();
  const std::int64_t change = add(*store_, Label::kSuccess, 3, "a");
  add(*other_, Label::kViolation, 2, "b");
  EXPECT_FALSE(ta_->wait(verb_, change, Clock::now() + milliseconds(400)));
  EXPECT_EQ(store_->get_verb_by_id(verb_)->trained_through, 0);
  // Both have tried by now, or soon (claims queue behind each other's
  // fsyncs on a slow disk): the held claim refused them.
  for (int i = 0; i < 1000 && (ta_->stats().claims_refused == 0 || tb_->stats().claims_refused == 0); ++i)
    std::this_thread::sleep_for(milliseconds(10));
  EXPECT_GT(ta_->stats().claims_refused, 0u);
  EXPECT_GT(tb_->stats().claims_refused, 0u);
  EXPECT_TRUE(ta_->stats().seconds.empty() && tb_->stats().seconds.empty()) << "nothing trained meanwhile";
  // Released: one of them builds both changes; both see them.
  ASSERT_TRUE(store_->release_training(verb_, "process-c").ok());
  const std::int64_t last = store_->get_verb_by_id(verb_)->changes;
  ASSERT_TRUE(ta_->wait(verb_, last, Clock::now() + std::chrono::seconds(60)));
  ASSERT_TRUE(tb_->wait(verb_, last, Clock::now() + std::chrono::seconds(60)));
  expect_each_training_stored();
  for (ModelKind kind : {ModelKind::kSignature, ModelKind::kVfsmPositive, ModelKind::kVfsmNegative}) {
    EXPECT_EQ(trainings(kind), 1u) << model_kind_name(kind) << ": built once";
  }
}

TEST_P(TrainerClaimsTest, ADeadBuildersLeaseRunsOutAndAnotherProcessBuilds) {
  // A process claimed the verb and died mid-build: nobody releases its claim.
  constexpr milliseconds kLease(700);
  const auto claimed_at = Clock::now();  // before: the lease runs from the claim's own clock reading
  auto held = store_->claim_training(verb_, "process-dead", kLease);
  ASSERT_TRUE(held.ok() && held->granted);
  start();
  const std::int64_t change = add(*other_, Label::kSuccess, 3, "a");
  ASSERT_TRUE(tb_->wait(verb_, change, Clock::now() + std::chrono::seconds(60)));
  EXPECT_GE(Clock::now() - claimed_at, kLease) << "built before the dead process's lease ran out";
  ASSERT_TRUE(ta_->wait(verb_, change, Clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(store_->get_verb_by_id(verb_)->trained_through, change);
  expect_each_training_stored();
}

INSTANTIATE_TEST_SUITE_P(Backends, TrainerClaimsTest, ::testing::Values("sqlite", "postgres"),
                         verbd::testing::backend_name);

}  // namespace
}  // namespace verbd::jobs
