// Store::claim_training / release_training on both backends (issue #20;
// PostgreSQL with VERBD_TEST_POSTGRES): one owner at a time holds a verb,
// renewals keep it, a release or an expired lease frees it, the claim goes
// with its verb, and two store instances on one database (two processes)
// see each other's claims.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "storage/store_fixture.h"
#include "support/two_processes.h"

namespace verbd::storage::testing {
namespace {

using std::chrono::milliseconds;

struct Demos : StoreTest {
  using StoreTest::demo;
};

class TrainingClaimTest : public verbd::testing::TwoStoresTest {
 protected:
  void SetUp() override {
    TwoStoresTest::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    store_ = a_.get();
    auto v = store_->create_verb("go", {"agent"}, std::nullopt);
    ASSERT_TRUE(v.ok());
    verb_ = v->id;
  }
  Store* store_ = nullptr;
  bool claim(Store& store, const std::string& owner, milliseconds lease = milliseconds(10000)) {
    auto c = store.claim_training(verb_, owner, lease);
    EXPECT_TRUE(c.ok()) << c.error().message;
    return c.ok() && c->granted;
  }
  std::int64_t verb_ = 0;
};

TEST_P(TrainingClaimTest, OneOwnerAtATimeUntilItReleases) {
  EXPECT_TRUE(claim(*store_, "a"));
  EXPECT_FALSE(claim(*store_, "b"));
  EXPECT_TRUE(claim(*store_, "a")) << "a renewal";
  EXPECT_FALSE(claim(*store_, "b"));
  ASSERT_TRUE(store_->release_training(verb_, "b").ok());  // b holds nothing: a keeps it
  EXPECT_FALSE(claim(*store_, "b"));
  ASSERT_TRUE(store_->release_training(verb_, "a").ok());
  EXPECT_TRUE(claim(*store_, "b"));
  EXPECT_FALSE(claim(*store_, "a"));
}

TEST_P(TrainingClaimTest, AnExpiredLeaseIsTakenOver) {
  // A lease long enough that the claim's own commit (an fsync) and a slow
  // machine leave the refusal below inside it.
  EXPECT_TRUE(claim(*store_, "dead", milliseconds(1000)));
  EXPECT_FALSE(claim(*store_, "b"));
  std::this_thread::sleep_for(milliseconds(1500));
  EXPECT_TRUE(claim(*store_, "b"));
  EXPECT_FALSE(claim(*store_, "dead")) << "the old owner lost it";
}

TEST_P(TrainingClaimTest, TheClaimReadsTheVerbsCountersAndGoesWithTheVerb) {
  ASSERT_TRUE(store_->add_demonstration("go", Demos::demo(Label::kSuccess, 3), std::nullopt).ok());
  auto c = store_->claim_training(verb_, "a", milliseconds(10000));
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->granted);
  EXPECT_EQ(c->changes, 1);
  EXPECT_EQ(c->trained_through, 0);
  const std::uint64_t generation = store_->generation();
  ASSERT_TRUE(store_->release_training(verb_, "a").ok());
  EXPECT_EQ(store_->generation(), generation) << "claims are job writes";

  EXPECT_TRUE(claim(*store_, "a"));
  ASSERT_TRUE(store_->delete_verb("go").ok());
  EXPECT_EQ(store_->claim_training(verb_, "b", milliseconds(1000)).error().code, ErrorCode::kNotFound);
  // A verb created again (under the deleted one's id on SQLite) starts unclaimed.
  auto again = store_->create_verb("go", {"agent"}, std::nullopt);
  ASSERT_TRUE(again.ok());
  verb_ = again->id;
  EXPECT_TRUE(claim(*store_, "b"));
}

TEST_P(TrainingClaimTest, TwoStoresOnOneDatabaseSeeEachOthersClaims) {
  EXPECT_TRUE(claim(*a_, "a"));
  EXPECT_FALSE(claim(*b_, "b"));
  ASSERT_TRUE(a_->release_training(verb_, "a").ok());
  EXPECT_TRUE(claim(*b_, "b"));
  EXPECT_FALSE(claim(*a_, "a"));
}

// Many owners claiming at once through both stores: exactly one is granted.
TEST_P(TrainingClaimTest, OfManySimultaneousClaimsOneIsGranted) {
  for (int round = 0; round < 5; ++round) {
    std::atomic<int> granted{0};
    std::vector<std::thread> threads;
    for (int i = 0; i < 8; ++i) {
      threads.emplace_back([&, i] {
        Store& s = i % 2 ? *a_ : *b_;
        auto c = s.claim_training(verb_, "owner-" + std::to_string(round) + "-" + std::to_string(i),
                                  milliseconds(10000));
        EXPECT_TRUE(c.ok()) << c.error().message;
        if (c.ok() && c->granted) ++granted;
      });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(granted.load(), 1) << "round " << round;
    // Free it for the next round: release by every owner (only the holder's counts).
    for (int i = 0; i < 8; ++i) {
      ASSERT_TRUE(a_->release_training(verb_, "owner-" + std::to_string(round) + "-" + std::to_string(i)).ok());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, TrainingClaimTest, ::testing::Values("sqlite", "postgres"),
                         verbd::testing::backend_name);

}  // namespace
}  // namespace verbd::storage::testing
