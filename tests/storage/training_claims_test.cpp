// Store::claim_training / release_training on SQLite (issue #20): one owner
// at a time holds a verb, renewals keep it, a release or an expired lease
// frees it, the claim goes with its verb, and two store instances on one
// file (two processes) see each other's claims.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "storage/store_fixture.h"

namespace verbd::storage::testing {
namespace {

using std::chrono::milliseconds;

class TrainingClaimTest : public StoreTest {
 protected:
  void SetUp() override {
    StoreTest::SetUp();
    auto v = store_->create_verb("go", {"agent"}, std::nullopt);
    ASSERT_TRUE(v.ok());
    verb_ = v->id;
  }
  bool claim(Store& store, const std::string& owner, milliseconds lease = milliseconds(10000)) {
    auto c = store.claim_training(verb_, owner, lease);
    EXPECT_TRUE(c.ok()) << c.error().message;
    return c.ok() && c->granted;
  }
  std::int64_t verb_ = 0;
};

TEST_F(TrainingClaimTest, OneOwnerAtATimeUntilItReleases) {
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

TEST_F(TrainingClaimTest, AnExpiredLeaseIsTakenOver) {
  EXPECT_TRUE(claim(*store_, "dead", milliseconds(150)));
  EXPECT_FALSE(claim(*store_, "b"));
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_TRUE(claim(*store_, "b"));
  EXPECT_FALSE(claim(*store_, "dead")) << "the old owner lost it";
}

TEST_F(TrainingClaimTest, TheClaimReadsTheVerbsCountersAndGoesWithTheVerb) {
  ASSERT_TRUE(store_->add_demonstration("go", demo(Label::kSuccess, 3), std::nullopt).ok());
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
  // SQLite reuses the deleted verb's id: the new verb starts unclaimed.
  auto again = store_->create_verb("go", {"agent"}, std::nullopt);
  ASSERT_TRUE(again.ok());
  ASSERT_EQ(again->id, verb_);
  EXPECT_TRUE(claim(*store_, "b"));
}

TEST_F(TrainingClaimTest, TwoStoresOnOneFileSeeEachOthersClaims) {
  auto other = SqliteStore::open({path_, 2000});
  ASSERT_TRUE(other.ok()) << other.error().message;
  EXPECT_TRUE(claim(*store_, "a"));
  EXPECT_FALSE(claim(**other, "b"));
  ASSERT_TRUE(store_->release_training(verb_, "a").ok());
  EXPECT_TRUE(claim(**other, "b"));
  EXPECT_FALSE(claim(*store_, "a"));
}

}  // namespace
}  // namespace verbd::storage::testing
