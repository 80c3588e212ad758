// The Store on both backends (store_fixture.h): schema migration and refusal, verbs, demonstrations,
// pagination, idempotency records, concurrent readers and writers. The
// training contract (change counters, training reads, write_models) is in
// training_store_test.cpp.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <thread>

#include "store_fixture.h"

namespace verbd::storage {
namespace {

using testing::StoreTest;

TEST_F(StoreTest, MigratesToTheCurrentVersionAndReopens) {
  auto st = store_->stats();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st->schema_version, schema_version());
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  reopen();
  EXPECT_TRUE(store_->get_verb("go").ok());
}

TEST_F(StoreTest, RefusesNewerAndForeignFiles) {
  VERBD_SQLITE_ONLY("a newer user_version, a foreign file and junk bytes are SQLite files (PgStoreTest refuses a newer PostgreSQL schema)");
  store_.reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, ("PRAGMA user_version=" + std::to_string(SqliteStore::kSchemaVersion + 1)).c_str(), nullptr, nullptr, nullptr);
  sqlite3_close(db);
  auto newer = SqliteStore::open({path_, 2000});
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.error().code, ErrorCode::kInvalid);
  EXPECT_NE(newer.error().message.find("newer"), std::string::npos);

  const auto foreign = (dir_ / "foreign.db").string();
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  auto f = SqliteStore::open({foreign, 2000});
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("not a verbd database"), std::string::npos);

  const auto junk = (dir_ / "junk.db").string();
  FILE* j = std::fopen(junk.c_str(), "w");
  std::fputs("this is not sqlite at all, not even close; padding padding padding padding padding", j);
  std::fclose(j);
  EXPECT_FALSE(SqliteStore::open({junk, 2000}).ok());
}

TEST_F(StoreTest, VerbsAreUniqueAndDeleteCascades) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  auto dup = store_->create_verb("go", {}, std::nullopt);
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.error().code, ErrorCode::kConflict);
  auto d = store_->add_demonstration("go", demo(Label::kSuccess, 3), std::nullopt);
  ASSERT_TRUE(d.ok()) << d.error().message;
  ASSERT_TRUE(store_->delete_verb("go").ok());
  EXPECT_EQ(store_->get_demonstration(d->id, false).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(store_->stats()->models, 0);
  EXPECT_EQ(store_->delete_verb("go").error().code, ErrorCode::kNotFound);
}

TEST_F(StoreTest, BindingRolesMustBeRolesOfTheVerb) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  auto d = demo(Label::kSuccess, 2);
  d.binding = {{"pilot", "r2"}};
  auto r = store_->add_demonstration("go", d, std::nullopt);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalid);
  EXPECT_EQ(r.error().where, "binding.pilot");
  EXPECT_EQ(store_->stats()->demonstrations, 0);  // rolled back
}

TEST_F(StoreTest, ImportIsAllOrNothing) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  std::vector<NewDemonstration> ds = {demo(Label::kSuccess, 3), demo(Label::kSuccess, 4)};
  ds[1].binding = {{"nobody", "x"}};
  EXPECT_FALSE(store_->add_demonstrations("go", ds, std::nullopt).ok());
  EXPECT_EQ(store_->stats()->demonstrations, 0);
  EXPECT_EQ(store_->get_verb("go")->changes, 0);  // the counter was rolled back too
  auto added = store_->add_demonstrations("go", {ds[0], demo(std::nullopt, 2)}, std::nullopt);
  ASSERT_TRUE(added.ok());
  EXPECT_EQ(added->ids.size(), 2u);
  EXPECT_EQ(added->change, 1);
}

TEST_F(StoreTest, PaginationWalksEveryDemonstrationOnce) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  for (int i = 0; i < 11; ++i) ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 2), std::nullopt).ok());
  Page page{4, 0};
  std::vector<std::int64_t> seen;
  for (int n = 0; n < 5; ++n) {
    auto p = store_->list_demonstrations("go", page, {});
    ASSERT_TRUE(p.ok());
    for (const auto& d : p->items) seen.push_back(d.id);
    if (!p->next_after_id) break;
    page.after_id = *p->next_after_id;
  }
  ASSERT_EQ(seen.size(), 11u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}

TEST_F(StoreTest, IdempotencyKeyIsClaimedOnce) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  const IdempotencyKey key{"k1", "POST /x abc"};
  auto first = store_->add_demonstration("go", demo(Label::kSuccess, 3), key);
  ASSERT_TRUE(first.ok());
  auto second = store_->add_demonstration("go", demo(Label::kSuccess, 3), key);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code, ErrorCode::kReplay);
  EXPECT_EQ(store_->stats()->demonstrations, 1);
  EXPECT_EQ(store_->get_verb("go")->changes, 1);  // the replay bumped nothing
  auto rec = store_->find_idempotency("k1");
  ASSERT_TRUE(rec.ok() && rec->has_value());
  EXPECT_EQ((*rec)->fingerprint, "POST /x abc");
  EXPECT_EQ((*rec)->ids, std::vector<std::int64_t>{first->id});
}

// Issue #17 finding 6: verbs and model versions page like the other lists.
TEST_F(StoreTest, VerbsAndModelVersionsArePaged) {
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(store_->create_verb("v" + std::to_string(i), {"agent"}, std::nullopt).ok());
  Page page{3, 0};
  std::vector<std::string> names;
  for (int n = 0; n < 5; ++n) {
    auto p = store_->list_verbs(page);
    ASSERT_TRUE(p.ok());
    EXPECT_LE(p->items.size(), 3u);
    for (const auto& v : p->items) names.push_back(v.name);
    if (!p->next_after_id) break;
    page.after_id = *p->next_after_id;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"v0", "v1", "v2", "v3", "v4", "v5", "v6"}));

  const auto v0 = store_->get_verb("v0")->id;
  for (int i = 0; i < 5; ++i) {
    const auto d = store_->add_demonstration("v0", demo(Label::kSuccess, 3 + i), std::nullopt);
    ASSERT_TRUE(d.ok());
    ASSERT_TRUE(store_->write_models(v0, d->change, {{ModelKind::kSignature, "{}", {d->id}}}).ok());
  }
  auto first = store_->list_model_versions("v0", ModelKind::kSignature, {2, 0});
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->items.size(), 2u);
  EXPECT_EQ(first->items[0].version, 1);
  ASSERT_TRUE(first->next_after_id.has_value());
  EXPECT_EQ(*first->next_after_id, 2);
  auto rest = store_->list_model_versions("v0", ModelKind::kSignature, {10, *first->next_after_id});
  ASSERT_TRUE(rest.ok());
  ASSERT_EQ(rest->items.size(), 3u);
  EXPECT_EQ(rest->items.front().version, 3);
  EXPECT_EQ(rest->items.back().version, 5);
  EXPECT_FALSE(rest->next_after_id.has_value());
}

// Issue #17 finding 6: an idempotency key expires; reused after its TTL it
// is a new request, and expired records are purged (at open and by claims).
TEST_F(StoreTest, IdempotencyKeysExpireAndArePurged) {
  auto short_ttl = options();
  // Long enough for the six fsynced writes before the replay check on a
  // slow disk (300 ms was not always), short enough to wait out twice.
  short_ttl.idempotency_ttl = std::chrono::milliseconds(1500);
  reopen(short_ttl);
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  const IdempotencyKey key{"k1", "POST /x abc"};
  ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 3), key).ok());
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 2), IdempotencyKey{"old" + std::to_string(i), "f"}).ok());
  }
  EXPECT_EQ(store_->add_demonstration("go", demo(std::nullopt, 3), key).error().code, ErrorCode::kReplay);
  ASSERT_TRUE(store_->find_idempotency("k1")->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(1600));
  // Expired: not found, and the key may be claimed again by another request.
  EXPECT_FALSE(store_->find_idempotency("k1")->has_value());
  const IdempotencyKey reused{"k1", "POST /x other"};
  auto again = store_->add_demonstration("go", demo(std::nullopt, 4), reused);
  ASSERT_TRUE(again.ok()) << again.error().message;
  auto rec = store_->find_idempotency("k1");
  ASSERT_TRUE(rec.ok() && rec->has_value());
  EXPECT_EQ((*rec)->fingerprint, "POST /x other");
  EXPECT_EQ((*rec)->ids, std::vector<std::int64_t>{again->id});

  auto rows = [&] { return count_rows("SELECT count(*) FROM idempotency_keys"); };
  // The claim purged the expired "old" records; only the live k1 is left.
  EXPECT_EQ(rows(), 1);
  // At open, whatever expired meanwhile is purged too.
  std::this_thread::sleep_for(std::chrono::milliseconds(1600));
  reopen(short_ttl);
  EXPECT_EQ(rows(), 0);
}

// A version-4 file (before keys expired) opens and is migrated.
TEST_F(StoreTest, AVersion4FileOpensWithItsIdempotencyKeys) {
  VERBD_SQLITE_ONLY("the migration of a version-4 SQLite file");
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, IdempotencyKey{"k1", "f"}).ok());
  store_.reset();
  downgrade_to_v5();
  exec_on_file("DROP INDEX idempotency_keys_by_age; PRAGMA user_version=4");
  reopen();
  EXPECT_EQ(store_->stats()->schema_version, SqliteStore::kSchemaVersion);
  auto rec = store_->find_idempotency("k1");
  ASSERT_TRUE(rec.ok() && rec->has_value());
  EXPECT_EQ((*rec)->kind, "verb");
}

TEST_F(StoreTest, ConcurrentReadersAndWriters) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 15; ++i)
        if (!store_->add_demonstration("go", demo(Label::kSuccess, 2 + (i + t) % 4), std::nullopt).ok()) ++failures;
    });
  }
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 50; ++i) {
        if (!store_->list_verbs().ok()) ++failures;
        auto m = store_->get_model("go", ModelKind::kSignature);
        if (!m.ok() && m.error().code != ErrorCode::kNotFound) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  // Every labelled upload counted once, and every one is in the training read.
  const auto v = store_->get_verb("go");
  EXPECT_EQ(v->changes, 45);
  EXPECT_EQ(v->demonstrations, 45);
  auto delta = store_->training_delta(v->id, 0);
  ASSERT_TRUE(delta.ok());
  EXPECT_EQ(delta->changed.size(), 45u);
  EXPECT_EQ(delta->through, 45);
  EXPECT_TRUE(store_->checkpoint().ok());
}

}  // namespace
}  // namespace verbd::storage
