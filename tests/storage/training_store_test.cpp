// The store's training contract (issue #16), on both backends: the writes train nothing and
// bump the verb's change counter only when a training set changed; the
// trainer's reads (training_delta full and incremental, training_backlog,
// verb_models) and its one write (write_models: versions as diffs,
// conflicts, unchanged sets); models_generation; the listener after COMMIT;
// and the migration of a version-5 file.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <vector>

#include "store_fixture.h"

namespace verbd::storage {
namespace {

using testing::StoreTest;

class TrainingStoreTest : public StoreTest {
 protected:
  void SetUp() override {
    StoreTest::SetUp();
    auto v = store_->create_verb("go", {"agent"}, std::nullopt);
    ASSERT_TRUE(v.ok());
    verb_ = v->id;
  }
  std::int64_t changes() { return store_->get_verb("go")->changes; }
  std::int64_t add(std::optional<Label> label, int n, const std::string& obj = "r2") {
    auto d = store_->add_demonstration("go", demo(label, n, obj), std::nullopt);
    EXPECT_TRUE(d.ok()) << d.error().message;
    return d.ok() ? d->id : 0;
  }
  static std::vector<std::int64_t> ids_of(const TrainingDelta& d) {
    std::vector<std::int64_t> out;
    for (const auto& t : d.changed) out.push_back(t.id);
    return out;
  }

  std::int64_t verb_ = 0;
};

using Ids = std::vector<std::int64_t>;

TEST_F(TrainingStoreTest, TheCounterMovesWithEveryWriteThatChangesATrainingSet) {
  EXPECT_EQ(changes(), 0);
  const auto u = add(std::nullopt, 2);
  const auto n = add(Label::kNeither, 2);
  EXPECT_EQ(changes(), 0);  // unlabelled and neither train nothing
  EXPECT_EQ(store_->get_demonstration(u, false)->change, 0);

  auto s = store_->add_demonstration("go", demo(Label::kSuccess, 3), std::nullopt);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->change, 1);
  EXPECT_EQ(changes(), 1);
  const auto v = add(Label::kViolation, 3);
  EXPECT_EQ(store_->get_demonstration(v, false)->change, 2);

  // Relabels: null <-> neither and a label set again change no class.
  EXPECT_EQ(store_->set_label(u, Label::kNeither)->change, 0);
  EXPECT_EQ(store_->set_label(v, Label::kViolation)->change, 2);
  EXPECT_EQ(changes(), 2);
  EXPECT_EQ(store_->set_label(n, Label::kSuccess)->change, 3);       // into
  EXPECT_EQ(store_->set_label(n, Label::kViolation)->change, 4);     // between
  EXPECT_EQ(store_->set_label(s->id, std::nullopt)->change, 5);      // out of
  EXPECT_EQ(changes(), 5);

  // Deletes: the change they made, 0 for one that trained nothing.
  EXPECT_EQ(*store_->delete_demonstration(u), 0);
  EXPECT_EQ(*store_->delete_demonstration(s->id), 0);  // unlabelled now
  EXPECT_EQ(*store_->delete_demonstration(v), 6);
  EXPECT_EQ(store_->delete_demonstration(v).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(changes(), 6);

  // An import bumps once however many it holds; one without a labelled
  // demonstration not at all, and says the counter as it is.
  auto imported = store_->add_demonstrations(
      "go", {demo(Label::kSuccess, 2), demo(std::nullopt, 2), demo(Label::kViolation, 2)}, std::nullopt);
  ASSERT_TRUE(imported.ok());
  EXPECT_EQ(imported->change, 7);
  EXPECT_EQ(store_->get_demonstration(imported->ids[0], false)->change, 7);
  EXPECT_EQ(store_->get_demonstration(imported->ids[1], false)->change, 0);
  auto plain = store_->add_demonstrations("go", {demo(std::nullopt, 2), demo(Label::kNeither, 2)}, std::nullopt);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->change, 7);
  EXPECT_EQ(changes(), 7);
  // Nothing was trained in any of these writes.
  EXPECT_EQ(store_->stats()->models, 0);
  EXPECT_EQ(store_->get_verb("go")->trained_through, 0);
}

TEST_F(TrainingStoreTest, AFullReadHoldsEveryLabelledDemonstrationLifted) {
  const auto a = add(Label::kSuccess, 3, "a");
  add(std::nullopt, 2, "b");
  const auto c = add(Label::kViolation, 4, "c");
  add(Label::kNeither, 2, "d");
  auto d = store_->training_delta(verb_, 0);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_TRUE(d->full);
  EXPECT_EQ(d->verb, "go");
  EXPECT_EQ(d->verb_id, verb_);
  EXPECT_EQ(d->through, 2);
  EXPECT_EQ(ids_of(*d), (Ids{a, c}));
  EXPECT_TRUE(d->removed.empty());
  EXPECT_EQ(d->changed[0].label, Label::kSuccess);
  EXPECT_EQ(d->changed[1].label, Label::kViolation);
  const auto expect = demo(Label::kSuccess, 3, "a");
  EXPECT_TRUE(d->changed[0].lifted == lift(expect.relational, expect.binding));
  EXPECT_EQ(d->changed[0].lifted.fluents[0].prop, "P0(agent)");
  EXPECT_FALSE(d->changed[0].excluded);

  EXPECT_EQ(store_->training_delta(verb_ + 100, 0).error().where, "verb");
}

TEST_F(TrainingStoreTest, AnIncrementalReadHoldsWhatChangedSinceTheLastBuild) {
  const auto a = add(Label::kSuccess, 3, "a");
  const auto b = add(Label::kSuccess, 4, "b");
  const auto c = add(Label::kViolation, 4, "c");
  const auto u = add(std::nullopt, 2, "u");
  ASSERT_TRUE(store_->write_models(verb_, 3, {{ModelKind::kSignature, "{}", {a, b}}}).ok());

  ASSERT_TRUE(store_->set_label(a, Label::kNeither).ok());  // 4: out of the success set
  ASSERT_TRUE(store_->set_label(u, Label::kSuccess).ok());  // 5: in
  ASSERT_TRUE(store_->delete_demonstration(c).ok());        // 6: a removal
  const auto e = add(Label::kSuccess, 5, "e");              // 7
  add(std::nullopt, 2, "f");                                // trains nothing: not in the read
  auto d = store_->training_delta(verb_, 3);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_FALSE(d->full);
  EXPECT_EQ(d->through, 7);
  EXPECT_EQ(ids_of(*d), (Ids{a, u, e}));
  EXPECT_EQ(d->changed[0].label, Label::kNeither);  // as it is now: it trains nothing
  EXPECT_TRUE(d->changed[0].lifted.fluents.empty());
  EXPECT_EQ(d->changed[1].label, Label::kSuccess);
  EXPECT_FALSE(d->changed[1].lifted.fluents.empty());
  EXPECT_EQ(d->removed, (Ids{c}));
  (void)b;

  // Only what came after `after`.
  auto later = store_->training_delta(verb_, 6);
  EXPECT_EQ(ids_of(*later), (Ids{e}));
  EXPECT_TRUE(later->removed.empty());
  // A build through 7 consumes the removal; a read from before that build
  // cannot be incremental any more and is full.
  ASSERT_TRUE(store_->write_models(verb_, 7, {}).ok());
  EXPECT_EQ(count_rows("SELECT count(*) FROM training_removals"), 0);
  auto stale = store_->training_delta(verb_, 3);
  EXPECT_TRUE(stale->full);
  EXPECT_EQ(ids_of(*stale), (Ids{b, u, e}));
  auto none = store_->training_delta(verb_, 7);
  EXPECT_FALSE(none->full);
  EXPECT_TRUE(none->changed.empty());
  // A counter this verb never reached (another verb under a reused id): full.
  EXPECT_TRUE(store_->training_delta(verb_, 99)->full);
}

TEST_F(TrainingStoreTest, DemonstrationsOverTheWorkLimitsAreExcludedInTheRead) {
  auto checked = options();
  checked.training_check = [](const RelationalTrace& t) -> std::optional<std::string> {
    if (t.fluents.size() > 5) return std::string("over --max-fluents");
    return std::nullopt;
  };
  std::vector<std::int64_t> told;
  checked.on_excluded = [&](const std::string& verb, std::int64_t id, const std::string&) {
    EXPECT_EQ(verb, "go");
    told.push_back(id);
  };
  reopen(checked);
  const auto small = add(Label::kSuccess, 3);
  const auto big = add(Label::kSuccess, 9);
  auto d = store_->training_delta(verb_, 0);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(ids_of(*d), (Ids{small, big}));
  EXPECT_FALSE(d->changed[0].excluded);
  ASSERT_TRUE(d->changed[1].excluded);
  EXPECT_EQ(*d->changed[1].excluded, "over --max-fluents");
  EXPECT_TRUE(d->changed[1].lifted.fluents.empty());
  ASSERT_TRUE(store_->training_delta(verb_, 0).ok());
  EXPECT_EQ(told, (Ids{big}));  // told once
  auto excluded = store_->excluded_from_training("go");
  ASSERT_EQ(excluded->size(), 1u);
  EXPECT_EQ((*excluded)[0].id, big);
  EXPECT_EQ(store_->training_traces("go")->size(), 1u);
  // Relabelled so that it trains nothing, it is no longer excluded.
  ASSERT_TRUE(store_->set_label(big, Label::kNeither).ok());
  EXPECT_TRUE(store_->excluded_from_training("go")->empty());
}

TEST_F(TrainingStoreTest, WriteModelsStoresVersionsAsDiffs) {
  const auto a = add(Label::kSuccess, 3, "a");
  const auto b = add(Label::kSuccess, 4, "b");
  auto w = store_->write_models(verb_, 2,
                                {{ModelKind::kSignature, R"({"v":1})", {b, a}},
                                 {ModelKind::kVfsmNegative, R"({"neg":1})", {}}});
  ASSERT_TRUE(w.ok()) << w.error().message;
  ASSERT_EQ(w->size(), 2u);
  EXPECT_EQ((*w)[0].kind, ModelKind::kSignature);
  EXPECT_EQ((*w)[0].version, 1);
  EXPECT_EQ((*w)[0].body, "");  // the caller has it
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->body, R"({"v":1})");
  EXPECT_EQ((*w)[0].trained_through, 2);
  auto m = store_->get_model("go", ModelKind::kSignature);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->trained_on, (Ids{a, b}));
  EXPECT_EQ(m->trained_through, 2);
  EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmNegative)->version, 1);  // a model with an empty set
  EXPECT_EQ(store_->get_verb("go")->trained_through, 2);

  ASSERT_TRUE(store_->set_label(a, Label::kNeither).ok());
  const auto c = add(Label::kSuccess, 5, "c");
  // The negative machine's set is unchanged: it keeps its version and body.
  ASSERT_TRUE(store_->write_models(verb_, 4,
                                   {{ModelKind::kSignature, R"({"v":2})", {b, c}},
                                    {ModelKind::kVfsmNegative, R"({"neg":2})", {}}})
                  .ok());
  auto neg = store_->get_model("go", ModelKind::kVfsmNegative);
  EXPECT_EQ(neg->version, 1);
  EXPECT_EQ(neg->body, R"({"neg":1})");
  EXPECT_EQ(neg->trained_through, 4);
  m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->version, 2);
  EXPECT_EQ(m->body, R"({"v":2})");
  EXPECT_EQ(m->trained_on, (Ids{b, c}));

  // The versions alone, as the answers of writes read them.
  const std::map<ModelKind, std::int64_t> versions{{ModelKind::kSignature, 2}, {ModelKind::kVfsmNegative, 1}};
  EXPECT_EQ(store_->model_versions(verb_).value(), versions);
  EXPECT_TRUE(store_->model_versions(verb_ + 1000).value().empty());  // no such verb: none

  auto hist = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_TRUE(hist.ok());
  ASSERT_EQ(hist->items.size(), 2u);
  EXPECT_EQ(hist->items[0].version, 1);
  EXPECT_EQ(hist->items[0].added, (Ids{a, b}));
  EXPECT_TRUE(hist->items[0].removed.empty());
  EXPECT_EQ(hist->items[0].count, 2);
  EXPECT_EQ(hist->items[0].trained_through, 2);
  EXPECT_EQ(hist->items[1].added, (Ids{c}));
  EXPECT_EQ(hist->items[1].removed, (Ids{a}));
  EXPECT_EQ(hist->items[1].count, 2);
  EXPECT_EQ(hist->items[1].trained_through, 4);
  EXPECT_FALSE(hist->items[1].created_at.empty());

  // Nothing left to train on: the model goes, its history stays; trained
  // again, it continues the history, diffed against its last version.
  ASSERT_TRUE(store_->delete_demonstration(b).ok());
  ASSERT_TRUE(store_->set_label(c, Label::kViolation).ok());
  ASSERT_TRUE(store_->write_models(verb_, 6, {{ModelKind::kSignature, std::nullopt, {}}}).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().where, "kind");
  EXPECT_EQ(store_->list_model_versions("go", ModelKind::kSignature, {})->items.size(), 2u);
  const auto d = add(Label::kSuccess, 3, "d");
  ASSERT_TRUE(store_->write_models(verb_, 7, {{ModelKind::kSignature, R"({"v":3})", {d}}}).ok());
  m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->version, 3);
  EXPECT_EQ(m->trained_on, (Ids{d}));
  hist = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_EQ(hist->items.size(), 3u);
  EXPECT_EQ(hist->items[2].added, (Ids{d}));
  EXPECT_EQ(hist->items[2].removed, (Ids{b, c}));
  EXPECT_EQ(hist->items[2].count, 1);

  // verb_models: every model with its set, for the trainer's cold start.
  auto all = store_->verb_models(verb_);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  for (const auto& model : *all) {
    EXPECT_EQ(model.trained_through, 7);
    if (model.kind == ModelKind::kSignature) {
      EXPECT_EQ(model.trained_on, (Ids{d}));
    }
  }
  EXPECT_EQ(store_->verb_models(verb_ + 100).error().where, "verb");
}

TEST_F(TrainingStoreTest, AStaleBuildIsRefused) {
  const auto a = add(Label::kSuccess, 3);
  add(Label::kSuccess, 4);
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, "{}", {a}}}).ok());
  // A build that read an older counter, or one this verb never reached.
  for (std::int64_t through : {1, 3}) {
    auto w = store_->write_models(verb_, through, {{ModelKind::kSignature, "{}", {}}});
    ASSERT_FALSE(w.ok()) << through;
    EXPECT_EQ(w.error().code, ErrorCode::kConflict);
  }
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->trained_on, (Ids{a}));  // untouched
  // The same change built again (a warm-up finding the models out of date):
  // written; with nothing to change, models_generation stays.
  const auto models = store_->models_generation();
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, "{}", {a}}}).ok());
  EXPECT_EQ(store_->models_generation(), models);
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, "{}", {}}}).ok());
  EXPECT_GT(store_->models_generation(), models);
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->version, 2);
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, "{}", {a}}}).ok());
  EXPECT_EQ(store_->write_models(verb_ + 100, 1, {}).error().where, "verb");
  // A model that changed between the read of its training set and the write
  // (here: the same kind twice in one build) refuses the build as a whole.
  const auto c = add(Label::kSuccess, 5);
  auto twice =
      store_->write_models(verb_, 3, {{ModelKind::kSignature, "{}", {a, c}}, {ModelKind::kSignature, "{}", {}}});
  ASSERT_FALSE(twice.ok());
  EXPECT_EQ(twice.error().code, ErrorCode::kConflict);
  EXPECT_EQ(store_->get_verb("go")->trained_through, 2);
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->version, 3);
}

TEST_F(TrainingStoreTest, ADeletedDemonstrationStaysInTheModelUntilTheNextBuild) {
  const auto a = add(Label::kSuccess, 3, "a");
  const auto b = add(Label::kSuccess, 4, "b");
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, "{}", {a, b}}}).ok());
  ASSERT_TRUE(store_->delete_demonstration(a).ok());
  // What the stored body was trained on; the build that drops it is a new version.
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->trained_on, (Ids{a, b}));
  ASSERT_TRUE(store_->write_models(verb_, 3, {{ModelKind::kSignature, "{}", {b}}}).ok());
  auto m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->version, 2);
  EXPECT_EQ(m->trained_on, (Ids{b}));
}

TEST_F(TrainingStoreTest, ModelsGenerationIgnoresUploads) {
  const auto models = store_->models_generation();
  const auto all = store_->generation();
  const auto a = add(Label::kSuccess, 3);
  ASSERT_TRUE(store_->set_label(a, Label::kViolation).ok());
  EXPECT_EQ(store_->models_generation(), models);
  EXPECT_GT(store_->generation(), all);
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kVfsmNegative, "{}", {a}}}).ok());
  EXPECT_GT(store_->models_generation(), models);
  auto after_build = store_->models_generation();
  ASSERT_TRUE(store_->create_verb("meet", {"agent"}, std::nullopt).ok());
  EXPECT_GT(store_->models_generation(), after_build);
  after_build = store_->models_generation();
  ASSERT_TRUE(store_->delete_verb("meet").ok());
  EXPECT_GT(store_->models_generation(), after_build);
  // A refused build changes nothing.
  after_build = store_->models_generation();
  EXPECT_FALSE(store_->write_models(verb_, 1, {}).ok());
  EXPECT_EQ(store_->models_generation(), after_build);
}

TEST_F(TrainingStoreTest, TheListenerHearsOfCommittedChangesOnly) {
  std::mutex mu;
  std::vector<std::pair<std::int64_t, std::int64_t>> heard;
  std::vector<std::int64_t> seen_committed;
  store_->set_training_listener([&](std::int64_t verb, std::int64_t change) {
    // After COMMIT: another connection already sees the new counter.
    auto v = store_->get_verb_by_id(verb);
    std::lock_guard lock(mu);
    heard.emplace_back(verb, change);
    seen_committed.push_back(v.ok() ? v->changes : -1);
  });
  add(std::nullopt, 2);  // no change: not heard
  const auto a = add(Label::kSuccess, 3);
  // Rolled back (the second binding is wrong, after the counter was bumped): not heard.
  auto bad = demo(Label::kSuccess, 2);
  bad.binding = {{"nobody", "x"}};
  EXPECT_FALSE(store_->add_demonstrations("go", {demo(Label::kSuccess, 2), bad}, std::nullopt).ok());
  // A replayed idempotency key rolls back too.
  const IdempotencyKey key{"k", "f"};
  ASSERT_TRUE(store_->add_demonstration("go", demo(Label::kViolation, 2), key).ok());
  EXPECT_FALSE(store_->add_demonstration("go", demo(Label::kViolation, 2), key).ok());
  ASSERT_TRUE(store_->set_label(a, Label::kNeither).ok());
  ASSERT_TRUE(store_->delete_demonstration(a).ok());  // trains nothing now: not heard
  ASSERT_TRUE(store_->write_models(verb_, 3, {}).ok());  // builds are not changes
  std::lock_guard lock(mu);
  using Heard = std::vector<std::pair<std::int64_t, std::int64_t>>;
  EXPECT_EQ(heard, (Heard{{verb_, 1}, {verb_, 2}, {verb_, 3}}));
  EXPECT_EQ(seen_committed, (Ids{1, 2, 3}));
  EXPECT_EQ(changes(), 3);
}

TEST_F(TrainingStoreTest, TheBacklogListsPendingVerbs) {
  ASSERT_TRUE(store_->create_verb("idle", {"agent"}, std::nullopt).ok());
  ASSERT_TRUE(store_->add_demonstration("idle", demo(std::nullopt, 2), std::nullopt).ok());
  EXPECT_TRUE(store_->training_backlog(false)->empty());
  EXPECT_TRUE(store_->training_backlog(true)->empty());
  const auto a = add(Label::kSuccess, 3);
  auto pending = store_->training_backlog(false);
  ASSERT_EQ(pending->size(), 1u);
  EXPECT_EQ((*pending)[0].verb_id, verb_);
  EXPECT_EQ((*pending)[0].changes, 1);
  EXPECT_EQ((*pending)[0].trained_through, 0);
  ASSERT_TRUE(store_->write_models(verb_, 1, {{ModelKind::kSignature, "{}", {a}}}).ok());
  EXPECT_TRUE(store_->training_backlog(false)->empty());
  // Caught up, it is still part of the warm-up (it has a labelled one); "idle" is not.
  auto warm = store_->training_backlog(true);
  ASSERT_EQ(warm->size(), 1u);
  EXPECT_EQ((*warm)[0].verb_id, verb_);
  EXPECT_EQ((*warm)[0].trained_through, 1);
  // Pending survives a restart: it is stored.
  add(Label::kViolation, 2);
  reopen();
  pending = store_->training_backlog(false);
  ASSERT_EQ(pending->size(), 1u);
  EXPECT_EQ((*pending)[0].changes, 2);
  EXPECT_EQ((*pending)[0].trained_through, 1);
}

// A version-5 file: its model history (whole training sets per version) is
// converted to diffs, and every verb with a labelled demonstration comes
// out pending, so that the trainer rebuilds it once.
TEST_F(TrainingStoreTest, AVersion5FileIsConvertedAndItsLabelledVerbsArePending) {
  VERBD_SQLITE_ONLY("the migration of a version-5 SQLite file");
  const auto a = add(Label::kSuccess, 3, "a");
  const auto b = add(Label::kSuccess, 4, "b");
  const auto c = add(Label::kViolation, 4, "c");
  ASSERT_TRUE(store_->create_verb("idle", {"agent"}, std::nullopt).ok());
  ASSERT_TRUE(store_->add_demonstration("idle", demo(std::nullopt, 2), std::nullopt).ok());
  ASSERT_TRUE(store_->set_label(a, Label::kNeither).ok());
  store_.reset();
  downgrade_to_v5();
  const auto v = std::to_string(verb_);
  const auto id = [](std::int64_t i) { return std::to_string(i); };
  // What schema 5 wrote for: a; a+b; b (a relabelled); and the machines.
  exec_on_file(
      "PRAGMA foreign_keys=ON;"
      "INSERT INTO models VALUES (" + v + ", 'signature', 3, '{\"s\":3}', '2026-01-01T00:00:03.000Z');"
      "INSERT INTO models VALUES (" + v + ", 'vfsm-negative', 1, '{\"n\":1}', '2026-01-01T00:00:03.000Z');"
      "INSERT INTO model_training VALUES (" + v + ", 'signature', " + id(b) + ");"
      "INSERT INTO model_training VALUES (" + v + ", 'vfsm-negative', " + id(c) + ");"
      "INSERT INTO model_versions VALUES (" + v + ", 'signature', 1, '[" + id(a) + "]', '2026-01-01T00:00:01.000Z');"
      "INSERT INTO model_versions VALUES (" + v + ", 'signature', 2, '[" + id(a) + "," + id(b) +
      "]', '2026-01-01T00:00:02.000Z');"
      "INSERT INTO model_versions VALUES (" + v + ", 'signature', 3, '[" + id(b) + "]', '2026-01-01T00:00:03.000Z');"
      "INSERT INTO model_versions VALUES (" + v + ", 'vfsm-negative', 1, '[" + id(c) +
      "]', '2026-01-01T00:00:03.000Z');");
  reopen();
  EXPECT_EQ(store_->stats()->schema_version, SqliteStore::kSchemaVersion);

  auto hist = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_TRUE(hist.ok()) << hist.error().message;
  ASSERT_EQ(hist->items.size(), 3u);
  EXPECT_EQ(hist->items[0].added, (Ids{a}));
  EXPECT_TRUE(hist->items[0].removed.empty());
  EXPECT_EQ(hist->items[0].count, 1);
  EXPECT_EQ(hist->items[1].added, (Ids{b}));
  EXPECT_TRUE(hist->items[1].removed.empty());
  EXPECT_EQ(hist->items[1].count, 2);
  EXPECT_TRUE(hist->items[2].added.empty());
  EXPECT_EQ(hist->items[2].removed, (Ids{a}));
  EXPECT_EQ(hist->items[2].count, 1);
  for (const auto& version : hist->items) EXPECT_EQ(version.trained_through, 0);
  EXPECT_EQ(hist->items[1].created_at, "2026-01-01T00:00:02.000Z");
  auto neg = store_->list_model_versions("go", ModelKind::kVfsmNegative, {});
  ASSERT_EQ(neg->items.size(), 1u);
  EXPECT_EQ(neg->items[0].added, (Ids{c}));

  // Pending once: the verb with labelled demonstrations, not "idle".
  auto verb = store_->get_verb("go");
  EXPECT_EQ(verb->changes, 1);
  EXPECT_EQ(verb->trained_through, 0);
  EXPECT_EQ(store_->get_verb("idle")->changes, 0);
  auto pending = store_->training_backlog(false);
  ASSERT_EQ(pending->size(), 1u);
  EXPECT_EQ((*pending)[0].verb_id, verb_);
  EXPECT_EQ(store_->get_demonstration(b, false)->change, 1);
  EXPECT_EQ(store_->get_demonstration(a, false)->change, 0);
  auto m = store_->get_model("go", ModelKind::kSignature);
  EXPECT_EQ(m->version, 3);
  EXPECT_EQ(m->trained_on, (Ids{b}));
  EXPECT_EQ(m->trained_through, 0);

  // The rebuild continues the converted history; a deleted demonstration no
  // longer leaves the stored training set behind the trainer's back.
  ASSERT_TRUE(store_->delete_demonstration(b).ok());
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->trained_on, (Ids{b}));
  auto d = store_->training_delta(verb_, 0);
  EXPECT_EQ(d->through, 2);
  EXPECT_EQ(ids_of(*d), (Ids{c}));
  ASSERT_TRUE(store_->write_models(verb_, 2, {{ModelKind::kSignature, std::nullopt, {}}}).ok());
  const auto e = add(Label::kSuccess, 3, "e");
  ASSERT_TRUE(store_->write_models(verb_, 3, {{ModelKind::kSignature, "{}", {e}}}).ok());
  hist = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_EQ(hist->items.size(), 4u);
  EXPECT_EQ(hist->items[3].version, 4);
  EXPECT_EQ(hist->items[3].added, (Ids{e}));
  EXPECT_EQ(hist->items[3].removed, (Ids{b}));
}

}  // namespace
}  // namespace verbd::storage
