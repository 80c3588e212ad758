// Trainer (server/jobs/trainer.h): models built off the write path equal a
// retrain from the stored demonstrations (the signature incrementally and
// by retrain, the Verb FSMs per class), whatever the order and grouping of
// the writes; versions record their diffs; a new trainer resumes pending
// training and seeds from the stored models; waits end on the change, the
// deadline, a cancel or the verb's deletion; under a memory budget the
// least recently built verbs' states are evicted and the models stay equal
// to a retrain.
#include "server/jobs/trainer.h"

#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/learn/training.h"
#include "storage/store_fixture.h"
#include "support/fault_vfs.h"

namespace verbd::jobs {
namespace {

using storage::NewDemonstration;
using verbd::testing::FaultVfs;
using Clock = std::chrono::steady_clock;

class TrainerTest : public storage::testing::StoreTest {
 protected:
  using Demos = std::map<std::int64_t, NewDemonstration>;  // what is stored of a verb, by id
  void TearDown() override {
    trainer_.reset();  // before the store it borrows
    StoreTest::TearDown();
  }
  void start_trainer(std::size_t max_memory_bytes = TrainerOptions{}.max_memory_bytes) {
    TrainerOptions options;
    options.max_memory_bytes = max_memory_bytes;
    start_trainer(options);
  }
  void start_trainer(TrainerOptions options) {
    options.retry_backoff = std::chrono::milliseconds(20);
    trainer_ = std::make_unique<Trainer>(*store_, options);
    ASSERT_TRUE(trainer_->start().ok());
  }
  // Waits until the verb's models include every change made so far.
  void settle(const std::string& verb = "go") {
    auto v = store_->get_verb(verb);
    ASSERT_TRUE(v.ok());
    ASSERT_TRUE(trainer_->wait(v->id, v->changes, Clock::now() + std::chrono::seconds(60)))
        << "changes " << v->changes << ", trained through " << store_->get_verb(verb)->trained_through;
    EXPECT_EQ(store_->get_verb(verb)->trained_through, v->changes);
  }
  std::int64_t add(const NewDemonstration& d, const std::string& verb = "go") {
    auto r = store_->add_demonstration(verb, d, std::nullopt);
    EXPECT_TRUE(r.ok()) << r.error().message;
    if (r.ok()) demos_of_[verb][r->id] = d;
    return r.ok() ? r->id : 0;
  }
  // The demonstrations of the verb that holds `id`.
  Demos& holding(std::int64_t id) {
    for (auto& [verb, demos] : demos_of_)
      if (demos.count(id)) return demos;
    ADD_FAILURE() << "no demonstration " << id;
    return demos_;
  }
  void relabel(std::int64_t id, std::optional<Label> label) {
    ASSERT_TRUE(store_->set_label(id, label).ok());
    holding(id)[id].label = label;
  }
  void remove(std::int64_t id) {
    ASSERT_TRUE(store_->delete_demonstration(id).ok());
    holding(id).erase(id);
  }

  // The ids of the demonstrations (as this test wrote them) labelled `label`, and their lifted traces.
  std::vector<std::int64_t> ids_labelled(Label label, const std::string& verb = "go") {
    std::vector<std::int64_t> ids;
    for (const auto& [id, d] : demos_of_[verb])
      if (d.label == label) ids.push_back(id);
    return ids;
  }
  std::vector<RelationalTrace> lifted(Label label, const std::string& verb = "go") {
    std::vector<RelationalTrace> out;
    for (const auto& [id, d] : demos_of_[verb])
      if (d.label == label) out.push_back(lift(d.relational, d.binding));
    return out;
  }
  // The bodies a retrain from scratch, in id order, gives.
  std::string retrained_signature(const std::string& verb = "go") {
    SymbolTable symbols;
    return train_signature(lifted(Label::kSuccess, verb), symbols).to_json(symbols).dump();
  }
  std::string retrained_vfsm(bool negative, const std::string& verb = "go") {
    SymbolTable symbols;
    return train_vfsm_body(lifted(negative ? Label::kViolation : Label::kSuccess, verb), symbols, negative).dump();
  }
  std::string stored_body(ModelKind kind, const std::string& verb = "go") const {
    auto m = store_->get_model(verb, kind);
    EXPECT_TRUE(m.ok()) << verb << " " << model_kind_name(kind) << ": " << m.error().message;
    return m.ok() ? nlohmann::json::parse(m->body).dump() : "";
  }
  // Every model equals a retrain from the demonstrations and holds exactly them.
  void expect_equal_to_a_retrain(const std::string& verb = "go") {
    SCOPED_TRACE(verb);
    const auto successes = ids_labelled(Label::kSuccess, verb), violations = ids_labelled(Label::kViolation, verb);
    if (successes.empty()) {
      EXPECT_EQ(store_->get_model(verb, ModelKind::kSignature).error().code, ErrorCode::kNotFound);
    } else {
      EXPECT_EQ(stored_body(ModelKind::kSignature, verb), retrained_signature(verb));
      EXPECT_EQ(store_->get_model(verb, ModelKind::kSignature)->trained_on, successes);
    }
    if (successes.empty() && violations.empty()) {
      EXPECT_EQ(store_->get_model(verb, ModelKind::kVfsmPositive).error().code, ErrorCode::kNotFound);
      EXPECT_EQ(store_->get_model(verb, ModelKind::kVfsmNegative).error().code, ErrorCode::kNotFound);
      return;
    }
    EXPECT_EQ(stored_body(ModelKind::kVfsmPositive, verb), retrained_vfsm(false, verb));
    EXPECT_EQ(stored_body(ModelKind::kVfsmNegative, verb), retrained_vfsm(true, verb));
    EXPECT_EQ(store_->get_model(verb, ModelKind::kVfsmPositive)->trained_on, successes);
    EXPECT_EQ(store_->get_model(verb, ModelKind::kVfsmNegative)->trained_on, violations);
  }
  std::int64_t version(ModelKind kind) const { return store_->get_model("go", kind)->version; }

  // Uploads, relabels and deletes across three verbs, each verb's models
  // checked against a retrain after every round; the trainer's memory
  // estimate never exceeds `budget` when looked at between builds.
  void train_several_verbs_within(std::size_t budget) {
    const std::vector<std::string> verbs = {"go", "take", "put"};
    for (const auto& verb : verbs) ASSERT_TRUE(store_->create_verb(verb, {"agent"}, std::nullopt).ok());
    start_trainer(budget);
    const char* objects[] = {"a", "b", "c", "d"};
    std::vector<std::int64_t> ids;
    for (int round = 0; round < 6; ++round) {
      for (std::size_t v = 0; v < verbs.size(); ++v) {
        const int i = round * 3 + static_cast<int>(v);
        const std::optional<Label> label = i % 4 == 3 ? std::optional<Label>(Label::kViolation)
                                           : i % 5 == 4 ? std::nullopt
                                                        : std::optional<Label>(Label::kSuccess);
        ids.push_back(add(demo(label, 2 + i % 5, objects[i % 4]), verbs[v]));
        ids.push_back(add(demo(Label::kSuccess, 3 + i % 3, objects[(i + 1) % 4]), verbs[v]));
      }
      if (round % 2 == 1) relabel(ids[ids.size() / 2], Label::kViolation);  // below the highest: a retrain
      if (round % 3 == 2) remove(ids[ids.size() / 3]);
      if (round == 4) relabel(ids.front(), std::nullopt);
      for (const auto& verb : verbs) {
        settle(verb);
        expect_equal_to_a_retrain(verb);
        EXPECT_LE(trainer_->stats().memory_bytes, budget);
      }
    }
  }

  std::unique_ptr<Trainer> trainer_;
  std::map<std::string, Demos> demos_of_;  // what is stored, by verb and id
  Demos& demos_ = demos_of_["go"];          // the verb most tests use
};

// Re-homed from the store's tests (before #16 the store trained in its
// write transactions): the same writes, now trained by the trainer.
TEST_F(TrainerTest, SuccessesTrainTheSignatureAndRelabelOrDeleteRetrainIt) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  std::vector<std::int64_t> ids;
  for (const auto& d : {demo(Label::kSuccess, 3, "a"), demo(Label::kViolation, 4, "b"), demo(Label::kSuccess, 5, "c"),
                        demo(std::nullopt, 2, "d"), demo(Label::kSuccess, 6, "e")}) {
    ids.push_back(add(d));
    settle();
  }
  EXPECT_EQ(version(ModelKind::kSignature), 3);  // one per success
  expect_equal_to_a_retrain();

  relabel(ids[2], Label::kNeither);
  settle();
  EXPECT_EQ(version(ModelKind::kSignature), 4);
  expect_equal_to_a_retrain();
  relabel(ids[3], Label::kSuccess);  // below the highest success: a retrain, not an alignment
  settle();
  expect_equal_to_a_retrain();
  remove(ids[0]);
  settle();
  expect_equal_to_a_retrain();
  // An incremental update after a retrain continues from the retrained model.
  add(demo(Label::kSuccess, 7, "f"));
  settle();
  expect_equal_to_a_retrain();
  // Losing every success removes the signature; the Verb FSMs stay while a violation is left.
  for (auto id : {ids[3], ids[4]}) remove(id);
  relabel(demos_.rbegin()->first, std::nullopt);
  settle();
  expect_equal_to_a_retrain();
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
  remove(ids[1]);
  settle();
  expect_equal_to_a_retrain();
}

TEST_F(TrainerTest, EachVerbFsmIsRetrainedOnlyWhenItsClassChanged) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  const auto s1 = add(demo(Label::kSuccess, 3, "a"));
  settle();
  EXPECT_EQ(version(ModelKind::kVfsmPositive), 1);
  EXPECT_EQ(version(ModelKind::kVfsmNegative), 1);  // the empty machine
  EXPECT_EQ(nlohmann::json::parse(store_->get_model("go", ModelKind::kVfsmNegative)->body)["machine"]["nodes"], 1);
  expect_equal_to_a_retrain();
  add(demo(std::nullopt, 2, "b"));  // trains nothing: no change, no build
  EXPECT_EQ(store_->get_verb("go")->changes, 1);
  const auto v = add(demo(Label::kViolation, 4, "c"));
  settle();
  EXPECT_EQ(version(ModelKind::kVfsmPositive), 1);
  EXPECT_EQ(version(ModelKind::kSignature), 1);
  EXPECT_EQ(version(ModelKind::kVfsmNegative), 2);
  expect_equal_to_a_retrain();
  relabel(v, Label::kSuccess);
  settle();
  EXPECT_EQ(version(ModelKind::kVfsmPositive), 2);
  EXPECT_EQ(version(ModelKind::kVfsmNegative), 3);
  expect_equal_to_a_retrain();
  auto hist = store_->list_model_versions("go", ModelKind::kVfsmPositive, {});
  ASSERT_TRUE(hist.ok());
  ASSERT_EQ(hist->items.size(), 2u);
  EXPECT_EQ(hist->items.back().added, (std::vector<std::int64_t>{v}));
  EXPECT_TRUE(hist->items.back().removed.empty());
  EXPECT_EQ(hist->items.back().count, 2);
  remove(s1);
  remove(v);
  settle();
  expect_equal_to_a_retrain();  // nothing labelled: no machines
}

TEST_F(TrainerTest, EveryVersionRecordsItsDiffAndTheChangeItIncludes) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  const auto a = add(demo(Label::kSuccess, 3, "a"));
  settle();
  const auto b = add(demo(Label::kSuccess, 4, "b"));
  settle();
  add(demo(Label::kViolation, 4, "c"));
  settle();
  relabel(a, Label::kNeither);
  settle();
  auto paged = store_->list_model_versions("go", ModelKind::kSignature, {});
  ASSERT_TRUE(paged.ok());
  const auto& v = paged->items;
  ASSERT_EQ(v.size(), 3u);  // a; a+b; b (the violation trains no signature)
  EXPECT_EQ(v[0].added, (std::vector<std::int64_t>{a}));
  EXPECT_EQ(v[0].count, 1);
  EXPECT_EQ(v[0].trained_through, 1);
  EXPECT_EQ(v[1].added, (std::vector<std::int64_t>{b}));
  EXPECT_EQ(v[1].count, 2);
  EXPECT_EQ(v[1].trained_through, 2);
  EXPECT_TRUE(v[2].added.empty());
  EXPECT_EQ(v[2].removed, (std::vector<std::int64_t>{a}));
  EXPECT_EQ(v[2].count, 1);
  EXPECT_EQ(v[2].trained_through, 4);
  // The model disappears with its last success; a new one continues the history.
  remove(b);
  settle();
  EXPECT_EQ(store_->get_model("go", ModelKind::kSignature).error().code, ErrorCode::kNotFound);
  add(demo(Label::kSuccess, 5, "d"));
  settle();
  EXPECT_EQ(version(ModelKind::kSignature), 4);
  expect_equal_to_a_retrain();
}

TEST_F(TrainerTest, ABurstIsCoalescedAndStillEqualsARetrain) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  std::vector<std::int64_t> ids;
  const char* objects[] = {"a", "b", "c", "d", "e", "f"};
  for (int i = 0; i < 40; ++i) {
    const std::optional<Label> label = i % 5 == 3 ? std::optional<Label>(Label::kViolation)
                                       : i % 7 == 4 ? std::nullopt
                                                    : std::optional<Label>(Label::kSuccess);
    ids.push_back(add(demo(label, 2 + i % 6, objects[i % 6])));
    if (i % 9 == 8) relabel(ids[static_cast<std::size_t>(i / 2)], Label::kSuccess);
    if (i % 11 == 10) remove(ids[static_cast<std::size_t>(i - 3)]);
  }
  settle();
  expect_equal_to_a_retrain();
  // Fewer builds than writes: changes that arrived during a build went into the next one.
  const auto versions = store_->list_model_versions("go", ModelKind::kSignature, {500, 0});
  ASSERT_TRUE(versions.ok());
  EXPECT_LE(static_cast<std::int64_t>(versions->items.size()), store_->get_verb("go")->changes);
}

TEST_F(TrainerTest, ANewTrainerBuildsWhatWasPendingAndSeedsFromTheStoredModels) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  for (int n = 2; n < 6; ++n) add(demo(Label::kSuccess, n, n % 2 ? "a" : "b"));
  settle();
  const auto before = version(ModelKind::kSignature);
  trainer_.reset();
  // Written while no trainer runs: pending, durably.
  const auto v = add(demo(Label::kViolation, 3, "c"));
  const auto verb = store_->get_verb("go");
  EXPECT_GT(verb->changes, verb->trained_through);
  reopen();
  start_trainer();
  settle();
  expect_equal_to_a_retrain();
  EXPECT_EQ(version(ModelKind::kSignature), before) << "the warm-up keeps a signature whose set did not change";
  // Seeded from the stored body, it goes on incrementally as a retrain would.
  add(demo(Label::kSuccess, 7, "d"));
  add(demo(Label::kSuccess, 4, "e"));
  settle();
  expect_equal_to_a_retrain();
  relabel(v, Label::kSuccess);
  settle();
  expect_equal_to_a_retrain();
}

// A success whose alignment would pass --max-alignment-work is left out of
// the signature, reported, and not in the signature's trained_on (it had
// been listed there, as if the signature held it); its Verb FSM holds it.
// Left out, it changes no stored model: no new signature version, and a new
// trainer, retraining because the stored set is not a prefix of the
// successes, finds the same set and writes nothing.
TEST_F(TrainerTest, ASuccessPastTheAlignmentWorkIsLeftOutOfTheSignatureAndOfItsTrainedOn) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  const NewDemonstration small = demo(Label::kSuccess, 3, "a"), big = demo(Label::kSuccess, 40, "b"),
                         other = demo(Label::kSuccess, 4, "c");
  // The least power of two that leaves the long success out and the other one in.
  const std::vector<RelationalTrace> traces = {lift(small.relational, small.binding), lift(big.relational, big.binding),
                                               lift(other.relational, other.binding)};
  std::size_t limit = 1;
  for (; limit < (std::size_t{1} << 30); limit *= 2) {
    SymbolTable symbols;
    std::vector<std::size_t> left_out;
    (void)train_signature(traces, symbols, limit, &left_out);
    if (left_out == std::vector<std::size_t>{1}) break;
  }
  ASSERT_LT(limit, std::size_t{1} << 30);
  TrainerOptions options;
  options.max_alignment_work = limit;
  std::mutex mu;
  std::vector<std::int64_t> reported;
  options.on_left_out = [&](std::int64_t, std::int64_t demonstration, const std::string& why) {
    EXPECT_NE(why.find("--max-alignment-work"), std::string::npos) << why;
    std::lock_guard lock(mu);
    reported.push_back(demonstration);
  };
  start_trainer(options);
  const auto a = add(small);
  settle();
  const auto b = add(big);
  settle();
  EXPECT_EQ(version(ModelKind::kSignature), 1);
  const auto c = add(other);
  settle();
  auto expect_models = [&] {
    SymbolTable symbols;
    EXPECT_EQ(stored_body(ModelKind::kSignature), train_signature(traces, symbols, limit).to_json(symbols).dump());
    EXPECT_EQ(store_->get_model("go", ModelKind::kSignature)->trained_on, (std::vector<std::int64_t>{a, c}));
    EXPECT_EQ(store_->get_model("go", ModelKind::kVfsmPositive)->trained_on, (std::vector<std::int64_t>{a, b, c}));
    EXPECT_EQ(version(ModelKind::kSignature), 2);
  };
  expect_models();
  {
    std::lock_guard lock(mu);
    EXPECT_EQ(reported, std::vector<std::int64_t>{b});
  }
  trainer_.reset();
  reopen();
  start_trainer(options);
  settle();
  expect_models();
  trainer_.reset();  // before `reported` and `mu`, which its callback uses
}

// A signature stored with other options than today's (one kept every
// training row before the rows were dropped) is not seeded from: updated,
// it would keep its old options and never equal a retrain again.
TEST_F(TrainerTest, ASignatureStoredWithOtherOptionsIsRetrainedNotSeeded) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  add(demo(Label::kSuccess, 3, "a"));
  add(demo(Label::kSuccess, 4, "b"));
  // Written as an older build wrote it: the same set, trained with rows.
  SignatureOptions with_rows = default_signature_options();
  with_rows.keep_rows = true;
  SymbolTable symbols;
  Signature old(with_rows);
  for (const auto& t : lifted(Label::kSuccess)) old.update(sequence_of(t, symbols));
  const auto verb = store_->get_verb("go");
  ASSERT_TRUE(store_->write_models(verb->id, verb->changes,
                                   {{ModelKind::kSignature, old.to_json(symbols).dump(), ids_labelled(Label::kSuccess)}})
                  .ok());
  ASSERT_NE(stored_body(ModelKind::kSignature), retrained_signature());
  start_trainer();
  settle();  // the warm-up: the stored set is right, its body is kept
  add(demo(Label::kSuccess, 5, "c"));
  settle();
  expect_equal_to_a_retrain();
  EXPECT_FALSE(nlohmann::json::parse(stored_body(ModelKind::kSignature)).at("options").at("keep_rows").get<bool>());
}

// Re-homed from the store's tests (OpenTrainsMissingVfsmsOfAnOlderFile): a
// file of schema 5 opens with its labelled verbs pending, and the trainer
// builds them once at start.
TEST_F(TrainerTest, AnOlderFilesVerbsAreBuiltAtStart) {
  VERBD_SQLITE_ONLY("a version-5 SQLite file");
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  add(demo(Label::kSuccess, 3, "a"));
  add(demo(Label::kViolation, 4, "b"));
  add(demo(Label::kSuccess, 5, "c"));
  store_.reset();
  downgrade_to_v5();  // a file holding no models, as schema 5 wrote it
  reopen();
  const auto verb = store_->get_verb("go");
  EXPECT_EQ(verb->changes, 1);
  EXPECT_EQ(verb->trained_through, 0);
  start_trainer();
  settle();
  expect_equal_to_a_retrain();
  EXPECT_EQ(version(ModelKind::kSignature), 1);
  EXPECT_EQ(version(ModelKind::kVfsmPositive), 1);
  EXPECT_EQ(version(ModelKind::kVfsmNegative), 1);
}

// A build whose write fails (here: every fsync fails) is counted, and
// retried after the backoff until the store takes it.
TEST_F(TrainerTest, AFailedBuildIsRetriedAfterTheBackoff) {
  VERBD_SQLITE_ONLY("fsync faults of the SQLite file (the fault VFS)");
  FaultVfs::instance().reset();
  auto on_faults = options();
  on_faults.vfs = FaultVfs::kName;
  reopen(on_faults);
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  add(demo(Label::kSuccess, 3, "a"));
  add(demo(Label::kViolation, 4, "b"));
  FaultVfs::instance().fail_all_syncs(true);
  std::vector<std::pair<std::int64_t, std::string>> errors;
  std::mutex mu;
  TrainerOptions options;
  options.retry_backoff = std::chrono::milliseconds(20);
  options.on_error = [&](std::int64_t verb, const std::string& why) {
    std::lock_guard lock(mu);
    errors.emplace_back(verb, why);
  };
  trainer_ = std::make_unique<Trainer>(*store_, options);
  ASSERT_TRUE(trainer_->start().ok());
  const auto verb_id = store_->get_verb("go")->id;
  for (int i = 0; i < 500 && trainer_->stats().builds_failed < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(trainer_->stats().builds_failed, 2u) << "failed, then failed again after the backoff";
  EXPECT_FALSE(trainer_->wait(verb_id, 2, Clock::now() + std::chrono::milliseconds(50)));
  EXPECT_TRUE(trainer_->queue_length() == 1u || trainer_->building(verb_id)) << "still dirty";
  {
    std::lock_guard lock(mu);
    ASSERT_FALSE(errors.empty());
    EXPECT_EQ(errors.front().first, verb_id);
  }
  FaultVfs::instance().fail_all_syncs(false);
  settle();
  expect_equal_to_a_retrain();
  EXPECT_TRUE(trainer_->stats().last_error.has_value());
  trainer_.reset();
  FaultVfs::instance().reset();
}

TEST_F(TrainerTest, WaitsEndOnTheirChangeTheirDeadlineACancelOrTheVerbsDeletion) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  trainer_ = std::make_unique<Trainer>(*store_, TrainerOptions{});  // not started: nothing trains
  const auto verb_id = store_->get_verb("go")->id;
  add(demo(Label::kSuccess, 3, "a"));
  EXPECT_TRUE(trainer_->wait(verb_id, 0, Clock::now()));  // nothing to wait for
  EXPECT_FALSE(trainer_->wait(verb_id, 1, Clock::now() + std::chrono::milliseconds(50)));
  std::atomic<bool> cancel{false};
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    cancel.store(true);
  });
  const auto t0 = Clock::now();
  EXPECT_FALSE(trainer_->wait(verb_id, 1, Clock::now() + std::chrono::seconds(60), &cancel));
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(30));
  canceller.join();

  ASSERT_TRUE(trainer_->start().ok());
  EXPECT_TRUE(trainer_->wait(verb_id, 1, Clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(trainer_->queue_length(), 0u);
  // A build is counted just after its models are stored (and the waiters woken).
  for (int i = 0; i < 500 && trainer_->stats().builds_ok == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto stats = trainer_->stats();
  EXPECT_GE(stats.builds_ok, 1u);
  EXPECT_EQ(stats.builds_failed, 0u);
  EXPECT_EQ(stats.seconds.at(ModelKind::kSignature).count, 1u);
  auto state = trainer_->trained(verb_id);
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->trained_through, 1);
  EXPECT_EQ(state->versions.at(ModelKind::kSignature), 1);

  // A verb deleted while someone waits on it releases the waiter (the API
  // tells the trainer of a deleted verb as here).
  add(demo(Label::kSuccess, 4, "b"));
  std::thread deleter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_TRUE(store_->delete_verb("go").ok());
    trainer_->verb_deleted(verb_id);
  });
  const auto t1 = Clock::now();
  EXPECT_FALSE(trainer_->wait(verb_id, 1000, Clock::now() + std::chrono::seconds(60)));
  EXPECT_LT(Clock::now() - t1, std::chrono::seconds(30));
  deleter.join();
  // A verb created again under the same id trains from nothing. (SQLite
  // reuses a deleted verb's id; PostgreSQL's come from a sequence and are
  // never reused, so there the verb created again is simply a new one.)
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  const auto again = store_->get_verb("go")->id;
  if (!on_postgres()) {
    ASSERT_EQ(again, verb_id) << "SQLite reused the id";
  }
  demos_.clear();
  add(demo(Label::kViolation, 3, "z"));
  settle();
  expect_equal_to_a_retrain();
  ASSERT_TRUE(trainer_->trained(again).has_value());
  EXPECT_FALSE(trainer_->trained(again)->versions.count(ModelKind::kSignature));
  trainer_->shutdown();
  EXPECT_FALSE(trainer_->wait(verb_id, 1000, Clock::now() + std::chrono::seconds(60)));
}

// The estimate grows with what a value holds.
TEST(TrainerMemoryEstimate, GrowsWithContent) {
  RelationalTrace small{{{"P(a)", 0, 2}}, 3};
  RelationalTrace more = small;
  more.fluents.push_back({"Q(b)", 1, 3});
  RelationalTrace longer = small;
  longer.fluents[0].prop = "a-proposition-name-past-any-short-string-buffer(a, b)";
  EXPECT_GT(estimated_bytes(small), sizeof(RelationalTrace));
  EXPECT_GT(estimated_bytes(more), estimated_bytes(small));
  EXPECT_GT(estimated_bytes(longer), estimated_bytes(small));

  SymbolTable symbols;
  const std::size_t empty = estimated_bytes(symbols);
  Signature signature;
  const std::size_t untrained = estimated_bytes(signature);
  signature.update(sequence_of(more, symbols));
  const std::size_t one = estimated_bytes(signature);
  EXPECT_GT(one, untrained);
  EXPECT_GT(estimated_bytes(symbols), empty);
  const std::size_t two_symbols = estimated_bytes(symbols);
  signature.update(sequence_of(longer, symbols));
  EXPECT_GT(estimated_bytes(signature), one);
  EXPECT_GT(estimated_bytes(symbols), two_symbols);
}

// With the default budget nothing is evicted, and the estimate grows with
// the demonstrations held.
TEST_F(TrainerTest, TheMemoryEstimateGrowsWithTheDemonstrationsHeld) {
  ASSERT_TRUE(store_->create_verb("go", {"agent"}, std::nullopt).ok());
  start_trainer();
  add(demo(Label::kSuccess, 3, "a"));
  settle();
  const auto one = trainer_->stats().memory_bytes;
  EXPECT_GT(one, 0u);
  for (int n = 2; n < 8; ++n) add(demo(n % 3 ? Label::kSuccess : Label::kViolation, n, "b"));
  settle();
  EXPECT_GT(trainer_->stats().memory_bytes, one);
  EXPECT_EQ(trainer_->stats().evictions, 0u);
}

// A budget of nothing: every state is evicted after its build (each counted),
// every build is a cold one, and the models still equal a retrain.
TEST_F(TrainerTest, WithNoMemoryEveryBuildIsColdAndStillEqualsARetrain) {
  train_several_verbs_within(0);
  const auto stats = trainer_->stats();
  EXPECT_EQ(stats.memory_bytes, 0u);
  EXPECT_EQ(stats.evictions, stats.builds_ok) << "every build left a state, and each was evicted";
  EXPECT_EQ(stats.builds_failed, 0u);
}

// A budget smaller than the three verbs' states: the least recently built are
// evicted, the estimate stays within the budget, and the models still equal
// a retrain.
TEST_F(TrainerTest, UnderATinyBudgetBuildsStillEqualARetrainAcrossVerbs) {
  constexpr std::size_t kBudget = 12 << 10;
  train_several_verbs_within(kBudget);
  const auto stats = trainer_->stats();
  EXPECT_GT(stats.evictions, 0u);
  EXPECT_LT(stats.evictions, stats.builds_ok) << "some states were kept";
  EXPECT_GT(stats.memory_bytes, 0u);
  EXPECT_LE(stats.memory_bytes, kBudget);
}

}  // namespace
}  // namespace verbd::jobs
