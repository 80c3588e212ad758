// SqliteStore: schema migration and refusal, verbs, demonstrations with
// transactional training, retraining on relabel and delete, pagination,
// idempotency records, concurrent readers and writers.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <thread>

#include "storage/sqlite_store.h"

namespace verbd::storage {
namespace {

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("verbd-store-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "s.db").string();
    auto s = SqliteStore::open({path_, 2000});
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(s).value();
  }
  void TearDown() override {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  static NewDemonstration demo(std::optional<Label> label, int n, const std::string& obj = "r2") {
    NewDemonstration d;
    d.label = label;
    d.binding = {{"agent", obj}};
    d.trace_format = "fluents";
    d.trace_json = "{}";
    for (int k = 0; k < n; ++k) d.relational.fluents.push_back({"P" + std::to_string(k % 4) + "(" + obj + ")", k, k + 2});
    d.relational.length = n + 2;
    return d;
  }
  // The signature a retrain from these demonstrations gives.
  static std::string trained(const std::vector<NewDemonstration>& ds) {
    std::vector<RelationalTrace> lifted;
    for (const auto& d : ds) lifted.push_back(lift(d.relational, d.binding));
    SymbolTable symbols;
    return train_signature(lifted, symbols).to_json(symbols).dump();
  }
  static std::string body_of(const Model& m) { return nlohmann::json::parse(m.body).dump(); }

  std::filesystem::path dir_;
  std::string path_;
  std::unique_ptr<SqliteStore> store_;
};

TEST_F(StoreTest, MigratesToTheCurrentVersionAndReopens) {
  auto st = store_->stats();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st->schema_version, SqliteStore::kSchemaVersion);
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  store_.reset();
  auto again = SqliteStore::open({path_, 2000});
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE((*again)->get_verb("go").ok());
}

TEST_F(StoreTest, RefusesNewerAndForeignFiles) {
  store_.reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_exec(db, "PRAGMA user_version=7", nullptr, nullptr, nullptr);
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

TEST_F(StoreTest, SuccessTrainsInTheSameTransactionAndRelabelOrDeleteRetrains) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  std::vector<NewDemonstration> ds = {demo(Label::kSuccess, 3, "a"), demo(Label::kViolation, 4, "b"),
                                      demo(Label::kSuccess, 5, "c"), demo(std::nullopt, 2, "d"),
                                      demo(Label::kSuccess, 6, "e")};
  std::vector<std::int64_t> ids;
  for (const auto& d : ds) ids.push_back(store_->add_demonstration("go", d, std::nullopt)->id);
  auto m = store_->get_model("go", ModelKind::kSignature);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->version, 3);
  EXPECT_EQ(m->trained_on, (std::vector<std::int64_t>{ids[0], ids[2], ids[4]}));
  EXPECT_EQ(body_of(*m), trained({ds[0], ds[2], ds[4]}));

  ASSERT_TRUE(store_->set_label(ids[2], Label::kNeither).ok());
  m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->version, 4);
  EXPECT_EQ(body_of(*m), trained({ds[0], ds[4]}));
  ASSERT_TRUE(store_->set_label(ids[3], Label::kSuccess).ok());
  EXPECT_EQ(body_of(*store_->get_model("go", ModelKind::kSignature)), trained({ds[0], ds[3], ds[4]}));
  ASSERT_TRUE(store_->delete_demonstration(ids[0]).ok());
  EXPECT_EQ(body_of(*store_->get_model("go", ModelKind::kSignature)), trained({ds[3], ds[4]}));
  // An incremental update after a retrain continues from the retrained model.
  auto extra = demo(Label::kSuccess, 7, "f");
  ASSERT_TRUE(store_->add_demonstration("go", extra, std::nullopt).ok());
  EXPECT_EQ(body_of(*store_->get_model("go", ModelKind::kSignature)), trained({ds[3], ds[4], extra}));
  // Losing every success removes the model.
  for (auto id : {ids[3], ids[4]}) ASSERT_TRUE(store_->delete_demonstration(id).ok());
  auto last = store_->list_demonstrations("go", {})->items.back().id;
  ASSERT_TRUE(store_->set_label(last, std::nullopt).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
}

TEST_F(StoreTest, EveryModelVersionRecordsWhatItWasTrainedOn) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  EXPECT_TRUE(store_->list_model_versions("go", ModelKind::kSignature, {})->items.empty());
  EXPECT_EQ(store_->list_model_versions("fly", ModelKind::kSignature, {}).error().code, ErrorCode::kNotFound);
  const auto a = store_->add_demonstration("go", demo(Label::kSuccess, 3, "a"), std::nullopt)->id;
  const auto b = store_->add_demonstration("go", demo(Label::kSuccess, 4, "b"), std::nullopt)->id;
  ASSERT_TRUE(store_->add_demonstration("go", demo(Label::kViolation, 4, "c"), std::nullopt).ok());
  ASSERT_TRUE(store_->set_label(a, Label::kNeither).ok());  // retrain on {b}
  auto paged = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_TRUE(paged.ok());
  auto* v = &paged->items;
  ASSERT_EQ(v->size(), 3u);  // a; a+b; b (the violation trains nothing)
  EXPECT_EQ((*v)[0].version, 1);
  EXPECT_EQ((*v)[0].trained_on, (std::vector<std::int64_t>{a}));
  EXPECT_EQ((*v)[1].trained_on, (std::vector<std::int64_t>{a, b}));
  EXPECT_EQ((*v)[2].version, 3);
  EXPECT_EQ((*v)[2].trained_on, (std::vector<std::int64_t>{b}));
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->version, 3);
  // The model disappears with its last success; a new one continues the
  // history rather than starting again at 1.
  ASSERT_TRUE(store_->delete_demonstration(b).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
  const auto d = store_->add_demonstration("go", demo(Label::kSuccess, 5, "d"), std::nullopt)->id;
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->version, 4);
  paged = store_->list_model_versions("go", ModelKind::kSignature, {});
  v = &paged->items;
  ASSERT_EQ(v->size(), 4u);
  EXPECT_EQ(v->back().trained_on, (std::vector<std::int64_t>{d}));
}

TEST_F(StoreTest, ImportIsAllOrNothing) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  std::vector<NewDemonstration> ds = {demo(Label::kSuccess, 3), demo(Label::kSuccess, 4)};
  ds[1].binding = {{"nobody", "x"}};
  EXPECT_FALSE(store_->add_demonstrations("go", ds, std::nullopt).ok());
  EXPECT_EQ(store_->stats()->demonstrations, 0);
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
  // The cached signature was rolled back too: the next upload trains from scratch.
  ASSERT_TRUE(store_->add_demonstration("go", ds[0], std::nullopt).ok());
  EXPECT_EQ(body_of(*store_->get_model("go", ModelKind::kSignature)), trained({ds[0]}));
}

TEST_F(StoreTest, PaginationWalksEveryDemonstrationOnce) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  for (int i = 0; i < 11; ++i) ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 2), std::nullopt).ok());
  Page page{4, 0};
  std::vector<std::int64_t> seen;
  for (int n = 0; n < 5; ++n) {
    auto p = store_->list_demonstrations("go", page);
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
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->version, 1);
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

  for (int i = 0; i < 5; ++i) ASSERT_TRUE(store_->add_demonstration("v0", demo(Label::kSuccess, 3 + i), std::nullopt).ok());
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
  store_.reset();
  SqliteOptions short_ttl{path_, 2000};
  short_ttl.idempotency_ttl = std::chrono::milliseconds(300);
  auto s = SqliteStore::open(short_ttl);
  ASSERT_TRUE(s.ok()) << s.error().message;
  store_ = std::move(s).value();
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  const IdempotencyKey key{"k1", "POST /x abc"};
  ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 3), key).ok());
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 2), IdempotencyKey{"old" + std::to_string(i), "f"}).ok());
  }
  EXPECT_EQ(store_->add_demonstration("go", demo(std::nullopt, 3), key).error().code, ErrorCode::kReplay);
  ASSERT_TRUE(store_->find_idempotency("k1")->has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  // Expired: not found, and the key may be claimed again by another request.
  EXPECT_FALSE(store_->find_idempotency("k1")->has_value());
  const IdempotencyKey reused{"k1", "POST /x other"};
  auto again = store_->add_demonstration("go", demo(std::nullopt, 4), reused);
  ASSERT_TRUE(again.ok()) << again.error().message;
  auto rec = store_->find_idempotency("k1");
  ASSERT_TRUE(rec.ok() && rec->has_value());
  EXPECT_EQ((*rec)->fingerprint, "POST /x other");
  EXPECT_EQ((*rec)->ids, std::vector<std::int64_t>{again->id});

  auto rows = [&] {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "SELECT count(*) FROM idempotency_keys", -1, &st, nullptr);
    sqlite3_step(st);
    const auto n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(db);
    return n;
  };
  // The claim purged the expired "old" records; only the live k1 is left.
  EXPECT_EQ(rows(), 1);
  // At open, whatever expired meanwhile is purged too.
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  store_.reset();
  s = SqliteStore::open(short_ttl);
  ASSERT_TRUE(s.ok()) << s.error().message;
  store_ = std::move(s).value();
  EXPECT_EQ(rows(), 0);
}

// A version-4 file (before keys expired) opens and is migrated.
TEST_F(StoreTest, AVersion4FileOpensWithItsIdempotencyKeys) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, IdempotencyKey{"k1", "f"}).ok());
  store_.reset();
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "DROP INDEX idempotency_keys_by_age; PRAGMA user_version=4", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  auto s = SqliteStore::open({path_, 2000});
  ASSERT_TRUE(s.ok()) << s.error().message;
  store_ = std::move(s).value();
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
  auto m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->trained_on.size(), 45u);
  EXPECT_EQ(m->version, 45);
  EXPECT_TRUE(store_->checkpoint().ok());
}

TEST_F(StoreTest, VfsmsAreRetrainedWithTheDemonstrationsAndVersioned) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  auto s1 = store_->add_demonstration("go", demo(Label::kSuccess, 3, "a"), std::nullopt);
  ASSERT_TRUE(s1.ok());
  auto pos = store_->get_model("go", ModelKind::kVfsmPositive);
  auto neg = store_->get_model("go", ModelKind::kVfsmNegative);
  ASSERT_TRUE(pos.ok());
  ASSERT_TRUE(neg.ok());
  EXPECT_EQ(pos->version, 1);
  EXPECT_EQ(pos->trained_on, (std::vector<std::int64_t>{s1->id}));
  EXPECT_TRUE(neg->trained_on.empty());
  // The body: the same learner over the same lifted traces, byte for byte.
  SymbolTable symbols;
  auto d = demo(Label::kSuccess, 3, "a");
  EXPECT_EQ(body_of(*pos), train_vfsm_body({lift(d.relational, d.binding)}, symbols).dump());
  const auto body = nlohmann::json::parse(pos->body);
  EXPECT_EQ(body["learner"], "sig");
  EXPECT_GT(body["machine"]["nodes"].get<int>(), 1);
  EXPECT_EQ(nlohmann::json::parse(neg->body)["machine"]["nodes"], 1);  // the empty machine

  // An unlabelled upload trains nothing; a violation only the negative machine.
  ASSERT_TRUE(store_->add_demonstration("go", demo(std::nullopt, 2, "b"), std::nullopt).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmPositive)->version, 1);
  auto v = store_->add_demonstration("go", demo(Label::kViolation, 4, "c"), std::nullopt);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmPositive)->version, 1);
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmNegative)->version, 2);
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmNegative)->trained_on, (std::vector<std::int64_t>{v->id}));
  // Relabel and delete retrain in their transactions.
  ASSERT_TRUE(store_->set_label(v->id, Label::kSuccess).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmPositive)->trained_on, (std::vector<std::int64_t>{s1->id, v->id}));
  EXPECT_TRUE(store_->get_model("go", ModelKind::kVfsmNegative)->trained_on.empty());
  auto hist = store_->list_model_versions("go", ModelKind::kVfsmPositive, {});
  ASSERT_TRUE(hist.ok());
  ASSERT_EQ(hist->items.size(), 2u);
  EXPECT_EQ(hist->items.back().trained_on, (std::vector<std::int64_t>{s1->id, v->id}));
  ASSERT_TRUE(store_->delete_demonstration(s1->id).ok());
  ASSERT_TRUE(store_->delete_demonstration(v->id).ok());
  // No labelled demonstration left: no machines.
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmPositive).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmNegative).error().code, ErrorCode::kNotFound);
}

TEST_F(StoreTest, OpenTrainsMissingVfsmsOfAnOlderFile) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  ASSERT_TRUE(store_->add_demonstration("go", demo(Label::kSuccess, 3, "a"), std::nullopt).ok());
  const std::string before = store_->get_model("go", ModelKind::kVfsmPositive)->body;
  store_.reset();
  {  // what a file from before Verb FSMs looks like
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "PRAGMA foreign_keys=ON; DELETE FROM models WHERE kind LIKE 'vfsm-%'; "
                               "DELETE FROM model_versions WHERE kind LIKE 'vfsm-%'", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  auto s = SqliteStore::open({path_, 2000});
  ASSERT_TRUE(s.ok()) << s.error().message;
  store_ = std::move(s).value();
  auto m = store_->get_model("go", ModelKind::kVfsmPositive);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->body, before);
  EXPECT_TRUE(store_->get_model("go", ModelKind::kVfsmNegative).ok());
}

}  // namespace
}  // namespace verbd::storage
