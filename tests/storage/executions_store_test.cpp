// The store (both backends): scenario sets and execution jobs (schema versions 3 and 4) —
// the migrations from version-2 and version-3 files, the job life cycle,
// re-queueing after a stop or a crash, filters and pagination, that job
// writes leave the model generation alone, and teaching episodes whose robot
// trace is stored with the job's outcome.
#include <gtest/gtest.h>

#include "storage/sqlite_store.h"
#include "store_fixture.h"

namespace verbd::storage {
namespace {

class JobStoreTest : public testing::StoreTest {
 protected:
  std::int64_t scenarios(int n) {
    auto s = store_->create_scenario_set("set", "[" + std::string(n > 0 ? "{}" : "") + std::string(n > 1 ? ",{}" : "") + "]", n, std::nullopt);
    EXPECT_TRUE(s.ok());
    return s->id;
  }
};

TEST_F(JobStoreTest, MigratesAVersion2FileKeepingItsData) {
  VERBD_SQLITE_ONLY("the migration of a version-2 SQLite file");
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  store_.reset();
  // What a version-2 file looks like: no scenarios, no executions.
  ASSERT_EQ(testing::exec_sql(path_, testing::kDowngradeToV5), "");
  ASSERT_EQ(testing::exec_sql(path_, "DROP TABLE executions; DROP TABLE scenarios; PRAGMA user_version=2"), "");
  reopen();
  auto st = store_->stats();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(st->schema_version, SqliteStore::kSchemaVersion);
  EXPECT_EQ(st->verbs, 1);
  EXPECT_EQ(st->scenario_sets, 0);
  EXPECT_TRUE(store_->get_verb("go").ok());
  const auto set = scenarios(2);
  auto job = store_->create_execution({"go", set, 1, R"({"planner":"uct"})"});
  ASSERT_TRUE(job.ok()) << job.error().message;
  EXPECT_EQ(job->status, JobStatus::kQueued);
}

TEST_F(JobStoreTest, ScenarioSetsRoundTripAndPaginate) {
  const auto a = store_->create_scenario_set("first", R"([{"verb":"go"}])", 1, std::nullopt);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->name, "first");
  EXPECT_EQ(a->count, 1);
  EXPECT_FALSE(a->scenarios_json);
  scenarios(2);
  scenarios(1);
  auto full = store_->get_scenario_set(a->id, true);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(*full->scenarios_json, R"([{"verb":"go"}])");
  EXPECT_EQ(store_->get_scenario_set(999, false).error().code, ErrorCode::kNotFound);
  auto p1 = store_->list_scenario_sets({2, 0});
  ASSERT_TRUE(p1.ok());
  ASSERT_EQ(p1->items.size(), 2u);
  ASSERT_TRUE(p1->next_after_id);
  auto p2 = store_->list_scenario_sets({2, *p1->next_after_id});
  ASSERT_TRUE(p2.ok());
  ASSERT_EQ(p2->items.size(), 1u);
  EXPECT_FALSE(p2->next_after_id);
}

TEST_F(JobStoreTest, UnknownVerbScenarioOrIndexIsRefused) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  auto v = store_->create_execution({"nope", set, 0, "{}"});
  EXPECT_EQ(v.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(v.error().where, "verb");
  auto s = store_->create_execution({"go", set + 7, 0, "{}"});
  EXPECT_EQ(s.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(s.error().where, "scenario");
  auto i = store_->create_execution({"go", set, 1, "{}"});
  EXPECT_EQ(i.error().code, ErrorCode::kInvalid);
  EXPECT_EQ(i.error().where, "index");
}

TEST_F(JobStoreTest, LifeCycleStampsTimesAndJobWritesKeepTheGeneration) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  const auto gen = store_->generation();
  auto job = store_->create_execution({"go", set, 0, R"({"planner":"uct"})"});
  ASSERT_TRUE(job.ok());
  EXPECT_EQ(job->attempts, 1);
  EXPECT_FALSE(job->started_at);
  auto running = store_->update_execution(job->id, {JobStatus::kRunning, std::nullopt, std::nullopt, std::nullopt});
  ASSERT_TRUE(running.ok());
  EXPECT_EQ(running->status, JobStatus::kRunning);
  EXPECT_TRUE(running->started_at);
  EXPECT_FALSE(running->finished_at);
  auto done = store_->update_execution(job->id, {JobStatus::kSucceeded, R"({"label":"success"})", std::nullopt, 4});
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->status, JobStatus::kSucceeded);
  EXPECT_EQ(*done->result_json, R"({"label":"success"})");
  EXPECT_EQ(*done->model_version, 4);
  EXPECT_TRUE(done->finished_at);
  EXPECT_EQ(store_->generation(), gen);
  EXPECT_EQ(store_->update_execution(99, {JobStatus::kFailed, std::nullopt, "x", std::nullopt}).error().code,
            ErrorCode::kNotFound);
  auto st = store_->stats();
  ASSERT_TRUE(st.ok());
  for (const auto& [status, n] : st->executions) EXPECT_EQ(n, status == JobStatus::kSucceeded ? 1 : 0);
}

TEST_F(JobStoreTest, RunningAndInterruptedJobsAreRequeuedAtTheNextStart) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  std::vector<std::int64_t> ids;
  for (int k = 0; k < 4; ++k) ids.push_back(store_->create_execution({"go", set, 0, "{}"})->id);
  ASSERT_TRUE(store_->update_execution(ids[0], {JobStatus::kRunning, {}, {}, {}}).ok());  // crashed
  ASSERT_TRUE(store_->update_execution(ids[1], {JobStatus::kInterrupted, {}, {}, {}}).ok());
  ASSERT_TRUE(store_->update_execution(ids[2], {JobStatus::kCancelled, {}, {}, {}}).ok());
  reopen();
  auto queued = store_->requeue_executions();
  ASSERT_TRUE(queued.ok());
  EXPECT_EQ(*queued, (std::vector<std::int64_t>{ids[0], ids[1], ids[3]}));
  EXPECT_EQ(store_->get_execution(ids[0])->attempts, 2);
  EXPECT_EQ(store_->get_execution(ids[1])->attempts, 2);
  EXPECT_EQ(store_->get_execution(ids[1])->status, JobStatus::kQueued);
  EXPECT_FALSE(store_->get_execution(ids[1])->finished_at);
  EXPECT_EQ(store_->get_execution(ids[2])->status, JobStatus::kCancelled);
  EXPECT_EQ(store_->get_execution(ids[3])->attempts, 1);
}

TEST_F(JobStoreTest, ListFiltersByVerbAndStatus) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  ASSERT_TRUE(store_->create_verb("avoid", {"agent", "enemy", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  const auto a = store_->create_execution({"go", set, 0, "{}"})->id;
  const auto b = store_->create_execution({"avoid", set, 0, "{}"})->id;
  const auto c = store_->create_execution({"go", set, 0, "{}"})->id;
  ASSERT_TRUE(store_->update_execution(c, {JobStatus::kFailed, {}, "boom", {}}).ok());
  ExecutionFilter f;
  f.verb = "go";
  auto go = store_->list_executions(f);
  ASSERT_TRUE(go.ok());
  ASSERT_EQ(go->items.size(), 2u);
  EXPECT_EQ(go->items[0].id, a);
  EXPECT_EQ(go->items[1].id, c);
  EXPECT_EQ(*go->items[1].error, "boom");
  f.status = JobStatus::kQueued;
  auto queued = store_->list_executions(f);
  ASSERT_EQ(queued->items.size(), 1u);
  EXPECT_EQ(queued->items[0].id, a);
  ExecutionFilter all;
  all.page.size = 2;
  auto p1 = store_->list_executions(all);
  ASSERT_EQ(p1->items.size(), 2u);
  EXPECT_EQ(p1->items[1].id, b);
  ASSERT_TRUE(p1->next_after_id);
  all.page.after_id = *p1->next_after_id;
  EXPECT_EQ(store_->list_executions(all)->items.size(), 1u);
  ExecutionFilter unknown;
  unknown.verb = "nope";
  EXPECT_EQ(store_->list_executions(unknown).error().code, ErrorCode::kNotFound);
  // Deleting a verb deletes its jobs.
  ASSERT_TRUE(store_->delete_verb("go").ok());
  EXPECT_EQ(store_->get_execution(a).error().code, ErrorCode::kNotFound);
  EXPECT_TRUE(store_->get_execution(b).ok());
}

TEST_F(JobStoreTest, MigratesAVersion3FileKeepingItsJobs) {
  VERBD_SQLITE_ONLY("the migration of a version-3 SQLite file");
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  const auto job = store_->create_execution({"go", set, 0, R"({"planner":"uct"})"})->id;
  store_.reset();
  // What a version-3 file looks like: jobs without the episode columns.
  ASSERT_EQ(testing::exec_sql(path_, testing::kDowngradeToV5), "");
  ASSERT_EQ(testing::exec_sql(path_,
                              "DROP INDEX executions_episodes; ALTER TABLE executions DROP COLUMN episode; "
                              "ALTER TABLE executions DROP COLUMN demonstration_id; PRAGMA user_version=3"),
            "");
  reopen();
  EXPECT_EQ(store_->stats()->schema_version, SqliteStore::kSchemaVersion);
  auto kept = store_->get_execution(job);
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_FALSE(kept->episode);
  EXPECT_FALSE(kept->demonstration_id);
  EXPECT_EQ(kept->request_json, R"({"planner":"uct"})");
}

NewDemonstration robot_trace() {
  NewDemonstration d;
  d.source = Source::kRobot;
  d.binding = {{"agent", "r"}, {"place", "p"}};
  d.trace_format = "states";
  d.trace_json = R"j({"states":[[],["Near(r,p)"]]})j";
  d.relational = {{{"Near(r,p)", 1, 2}}, 2};
  d.scenario = "scenarios/1#0";
  return d;
}

TEST_F(JobStoreTest, AnEpisodeStoresItsRobotTraceOnceWithItsOutcome) {
  ASSERT_TRUE(store_->create_verb("go", {"agent", "place"}, std::nullopt).ok());
  const auto set = scenarios(1);
  NewExecution ep{"go", set, 0, "{}"};
  ep.episode = true;
  const auto id = store_->create_execution(ep)->id;
  const auto plain = store_->create_execution({"go", set, 0, "{}"})->id;
  EXPECT_TRUE(store_->get_execution(id)->episode);
  const auto gen = store_->generation();
  const auto models_gen = store_->models_generation();
  auto done = store_->finish_episode(id, {JobStatus::kSucceeded, R"({"label":"success"})", std::nullopt, 1}, robot_trace());
  ASSERT_TRUE(done.ok()) << done.error().message;
  EXPECT_EQ(done->status, JobStatus::kSucceeded);
  ASSERT_TRUE(done->demonstration_id);
  EXPECT_GT(store_->generation(), gen);  // a new demonstration: cached readers must look again
  // Unlabelled: no training set changed, so nothing is pending and no model cache is stale.
  EXPECT_EQ(store_->get_verb("go")->changes, 0);
  EXPECT_EQ(store_->models_generation(), models_gen);
  auto demo = store_->get_demonstration(*done->demonstration_id, true);
  ASSERT_TRUE(demo.ok());
  EXPECT_EQ(demo->source, Source::kRobot);
  EXPECT_FALSE(demo->label);  // waits for the teacher
  EXPECT_EQ(*demo->scenario, "scenarios/1#0");
  EXPECT_EQ(demo->relational->fluents.size(), 1u);

  // A second attempt (a re-run after a crash) keeps the first trace.
  auto again = store_->finish_episode(id, {JobStatus::kSucceeded, R"({"label":"neither"})", std::nullopt, 1}, robot_trace());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->demonstration_id, done->demonstration_id);
  EXPECT_EQ(store_->get_verb("go")->demonstrations, 1);
  // Deleting the demonstration does not unlink it.
  ASSERT_TRUE(store_->delete_demonstration(*done->demonstration_id).ok());
  EXPECT_EQ(store_->get_execution(id)->demonstration_id, done->demonstration_id);

  // Not an episode, or a trace that already has a label: refused, nothing stored.
  EXPECT_EQ(store_->finish_episode(plain, {JobStatus::kSucceeded, "{}", std::nullopt, 1}, robot_trace()).error().code,
            ErrorCode::kInvalid);
  auto labelled = robot_trace();
  labelled.label = Label::kSuccess;
  EXPECT_EQ(store_->finish_episode(id, {JobStatus::kSucceeded, "{}", std::nullopt, 1}, labelled).error().where, "label");
  EXPECT_EQ(store_->get_verb("go")->demonstrations, 0);
  EXPECT_EQ(store_->get_execution(plain)->status, JobStatus::kQueued);

  ExecutionFilter episodes;
  episodes.verb = "go";
  episodes.episode = true;
  auto list = store_->list_executions(episodes);
  ASSERT_EQ(list->items.size(), 1u);
  EXPECT_EQ(list->items[0].id, id);
  episodes.episode = false;
  list = store_->list_executions(episodes);
  ASSERT_EQ(list->items.size(), 1u);
  EXPECT_EQ(list->items[0].id, plain);
}

}  // namespace
}  // namespace verbd::storage
