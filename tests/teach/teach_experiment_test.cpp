// The teaching experiment's runner (core/teach/teach_experiment.h): which
// trajectories run in which order, the pool size, results independent of
// the pool, and the first error stopping the run with its trajectory named.
#include "core/teach/teach_experiment.h"

#include <gtest/gtest.h>

#include <map>
#include <mutex>

namespace verbd {
namespace {

TeachExperimentSettings quick_settings() {
  TeachExperimentSettings s;
  s.verbs = {"go"};
  s.models = {TeachModel::kSignature, TeachModel::kMl};
  s.trajectories = 2;
  s.iterations = 20;
  s.max_actions = 4;
  s.generalization = 1;
  s.ml_depth = 1;
  s.generalization_offset = 100;
  return s;
}

class TeachExperimentRunner : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    symbols_ = new SymbolTable;
    auto d = teacher_demonstrations("generated", {"go"}, *symbols_, 3, 5);
    ASSERT_TRUE(d.ok()) << d.error().describe();
    demos_ = new DemonstrationSet(std::move(d).value());
  }
  static void TearDownTestSuite() {
    delete demos_;
    delete symbols_;
  }
  static SymbolTable* symbols_;
  static DemonstrationSet* demos_;
};
SymbolTable* TeachExperimentRunner::symbols_ = nullptr;
DemonstrationSet* TeachExperimentRunner::demos_ = nullptr;

TEST(TeachExperimentOptions, SingleThreadedPlannersWithTheSettings) {
  TeachExperimentSettings s = quick_settings();
  const TeachingOptions o = teach_experiment_options(s);
  EXPECT_EQ(o.execute.uct.threads, 1);
  EXPECT_EQ(o.ml.threads, 1);
  EXPECT_EQ(o.execute.uct.iterations, 20);
  EXPECT_EQ(o.max_actions, 4);
  EXPECT_EQ(o.ml.depth, 1);
  EXPECT_EQ(o.generalization, 1);
  EXPECT_EQ(o.generalization_seed, s.seed);
  EXPECT_EQ(o.generalization_offset, 100u);
  EXPECT_EQ(o.generalization_family, sim::ScenarioFamily::kTeacher);
}

// Without max_actions every execution takes its scene's horizon; the
// generalization check runs on the chosen family.
TEST(TeachExperimentOptions, TheScenesHorizonAndTheFamilyByDefaultAndOnRequest) {
  TeachExperimentSettings s;
  EXPECT_FALSE(teach_experiment_options(s).max_actions.has_value());
  EXPECT_EQ(teach_experiment_options(s).generalization_family, sim::ScenarioFamily::kTeacher);
  s.generalization_family = sim::ScenarioFamily::kHard;
  EXPECT_EQ(teach_experiment_options(s).generalization_family, sim::ScenarioFamily::kHard);
}

TEST(TeachExperimentThreads, AtLeastOneAtMostOnePerJob) {
  EXPECT_EQ(trajectory_threads(8, 3), 3);
  EXPECT_EQ(trajectory_threads(2, 30), 2);
  EXPECT_EQ(trajectory_threads(4, 0), 1);
  EXPECT_EQ(trajectory_threads(0, 5), 1);
}

TEST_F(TeachExperimentRunner, JobsRunTheSlowestModelFirst) {
  TeachExperimentSettings s = quick_settings();
  s.models = {TeachModel::kSignature, TeachModel::kCore, TeachModel::kMl};
  const auto jobs = trajectory_jobs(s, *demos_);
  ASSERT_EQ(jobs.size(), 6u);
  const TeachModel order[] = {TeachModel::kMl, TeachModel::kMl, TeachModel::kCore, TeachModel::kCore,
                              TeachModel::kSignature, TeachModel::kSignature};
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    EXPECT_EQ(jobs[i].model, order[i]) << i;
    EXPECT_EQ(jobs[i].n, static_cast<std::int32_t>(i % 2));
    EXPECT_EQ(jobs[i].verb, "go");
    EXPECT_EQ(jobs[i].episodes, static_cast<std::int32_t>(demos_->by_verb.at("go").size()) + 1);
  }
}

TEST_F(TeachExperimentRunner, ResultsDoNotDependOnThePool) {
  const TeachExperimentSettings s = quick_settings();
  const auto jobs = trajectory_jobs(s, *demos_);
  auto run = [&](std::int32_t threads) {
    std::mutex mu;
    std::map<std::pair<int, int>, std::string> out;  // (model, n) → labels
    std::int32_t episodes = 0;
    TrajectoryCallbacks cb;
    cb.episode = [&] {
      std::lock_guard lock(mu);
      ++episodes;
    };
    cb.finished = [&](const TrajectoryJob& job, const TrajectoryResult& r, double) -> Status {
      std::string labels;
      for (const auto& e : r.episodes) labels += std::string(label_name(e.label)) + ",";
      labels += std::to_string(r.generalization.success);
      std::lock_guard lock(mu);
      out[{static_cast<int>(job.model), job.n}] = labels;
      return Status::Ok();
    };
    const Status st = run_trajectories(*demos_, *symbols_, jobs, s, threads, cb);
    EXPECT_TRUE(st.ok()) << st.error().describe();
    std::int32_t expected = 0;
    for (const auto& j : jobs) expected += j.episodes;
    EXPECT_EQ(episodes, expected);
    return out;
  };
  const auto one = run(1);
  EXPECT_EQ(one.size(), jobs.size());
  EXPECT_EQ(run(2), one);
}

TEST_F(TeachExperimentRunner, TheFirstErrorStopsTheRunAndNamesItsTrajectory) {
  TeachExperimentSettings s = quick_settings();
  s.models = {TeachModel::kSignature};
  s.trajectories = 1;
  TrajectoryCallbacks cb;
  cb.finished = [](const TrajectoryJob&, const TrajectoryResult&, double) -> Status {
    return Error{"cannot write x.csv"};
  };
  const Status st = run_trajectories(*demos_, *symbols_, trajectory_jobs(s, *demos_), s, 2, cb);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "go sig trajectory 0: cannot write x.csv");
  // A verb without demonstrations fails in run_trajectory, named likewise.
  s.verbs = {"meet"};
  const Status missing = run_trajectories(*demos_, *symbols_, trajectory_jobs(s, *demos_), s, 1);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message.rfind("meet sig trajectory 0: ", 0), 0u) << missing.error().message;
}

TEST(CurveTable, HeaderAndOneRowPerCurve) {
  CurveSummary c;
  c.verb = "go";
  c.model = "sig";
  c.final_p_success = 0.5;
  c.mean_p_success = 0.25;
  c.final_f1 = 1.0;
  c.mean_planning_ms = 12.34;
  const std::string t = curve_table({c});
  EXPECT_EQ(t,
            "verb       model  P_fin P_mean F1_fin F1_mean    plan_ms  general\n"
            "go         sig     0.50   0.25   1.00      -       12.3        -\n");
}

}  // namespace
}  // namespace verbd
