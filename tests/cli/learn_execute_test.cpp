// `verbd learn` then `verbd execute`, run as a user would: on a generated
// scenario file, through the real binary.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <unistd.h>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "support/run_binary.h"

namespace {

using verbd::testing::CommandResult;

CommandResult run(const std::string& args) { return verbd::testing::run_verbd(args, false); }

class LearnExecute : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("verbd-cli-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    scenarios_ = (dir_ / "go.yaml").string();
    model_ = (dir_ / "go.json").string();
    ASSERT_EQ(run("scenarios generate --verb go --count 6 --seed 4 --out " + scenarios_).status, 0);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  std::string scenarios_, model_;
};

TEST_F(LearnExecute, FromAScenarioFileToAnExecutedVerb) {
  const CommandResult learn = run("learn --verb go --scenarios " + scenarios_ + " --out " + model_);
  ASSERT_EQ(learn.status, 0) << learn.out;
  const auto model = nlohmann::json::parse(std::ifstream(model_), nullptr, false);
  EXPECT_EQ(model["format"], "verbd.verb-model/1");
  EXPECT_EQ(model["verb"], "go");
  EXPECT_EQ(model["positive"]["format"], "verbd.vfsm/1");

  const CommandResult ex = run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --index 2 --json");
  ASSERT_EQ(ex.status, 0);
  const auto out = nlohmann::json::parse(ex.out, nullptr, false);
  ASSERT_TRUE(out.is_object()) << ex.out;
  EXPECT_EQ(out["label"], "success");
  EXPECT_EQ(out["trajectory"]["steps"].size(), out["actions"].size() + 1);
}

TEST_F(LearnExecute, LearnWritesTheMachinesAsDot) {
  const std::string dot = (dir_ / "go.dot").string();
  const CommandResult learn = run("learn --verb go --scenarios " + scenarios_ + " --out " + model_ + " --dot " + dot);
  ASSERT_EQ(learn.status, 0) << learn.out;
  std::ifstream in(dot);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.rfind("digraph \"go\" {", 0), 0u) << text;
  EXPECT_NE(text.find("subgraph \"cluster_p\""), std::string::npos);
  EXPECT_NE(text.find("Collision(agent,place)"), std::string::npos);
  // The ML baseline has no machine to draw.
  EXPECT_EQ(run("learn --verb go --model ml --scenarios " + scenarios_ + " --out " + model_ + " --dot " + dot).status, 2);
}

TEST_F(LearnExecute, BadUseIsAClearError) {
  ASSERT_EQ(run("learn --verb go --scenarios " + scenarios_ + " --out " + model_).status, 0);
  EXPECT_EQ(run("execute --verb avoid --model " + model_ + " --scenarios " + scenarios_).status, 2);
  EXPECT_EQ(run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --index 99").status, 2);
  EXPECT_EQ(run("execute --verb go --model /nonexistent --scenarios " + scenarios_).status, 1);
  // A Verb FSM model cannot drive the ML planner.
  EXPECT_EQ(run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --planner ml").status, 2);
  EXPECT_EQ(run("execute --verb go --model " + model_ + " --scenarios " + scenarios_ + " --depth 3").status, 2);
}

TEST_F(LearnExecute, TheMlBaselineFromAScenarioFileToAnExecutedVerb) {
  const std::string ml = (dir_ / "go-ml.json").string();
  const CommandResult learn = run("learn --verb go --model ml --scenarios " + scenarios_ + " --out " + ml);
  ASSERT_EQ(learn.status, 0) << learn.out;
  const auto model = nlohmann::json::parse(std::ifstream(ml), nullptr, false);
  EXPECT_EQ(model["format"], "verbd.verb-model/1");
  EXPECT_EQ(model["kind"], "ml");
  EXPECT_EQ(model["demonstrations"], 6);
  EXPECT_EQ(model["ml"]["format"], "verbd.ml/1");
  EXPECT_EQ(model["ml"]["traces"], 6);
  EXPECT_FALSE(model["ml"]["features"].empty());
  EXPECT_FALSE(model.contains("positive"));

  // --planner defaults to ml for an ml model; depth 3 keeps the test fast.
  const CommandResult ex =
      run("execute --verb go --model " + ml + " --scenarios " + scenarios_ + " --index 2 --depth 3 --json");
  ASSERT_EQ(ex.status, 0);
  const auto out = nlohmann::json::parse(ex.out, nullptr, false);
  ASSERT_TRUE(out.is_object()) << ex.out;
  EXPECT_EQ(out["planner"], "ml");
  EXPECT_TRUE(out["label"] == "success" || out["label"] == "neither" || out["label"] == "violation");
  EXPECT_EQ(out["trajectory"]["steps"].size(), out["actions"].size() + 1);
  EXPECT_GT(out["simulations"].get<std::int64_t>(), 0);
  EXPECT_FALSE(out["accepted"].get<bool>());

  // The text form names the label, and --planner ml may be given explicitly.
  const CommandResult text =
      run("execute --verb go --model " + ml + " --scenarios " + scenarios_ + " --index 2 --depth 3 --planner ml");
  ASSERT_EQ(text.status, 0);
  EXPECT_NE(text.out.find("go on "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(out["label"].get<std::string>()), std::string::npos) << text.out;
}

TEST_F(LearnExecute, ExecuteEvalRunsTheMlBaselineLeaveOneOut) {
  // Depth 2 and 10 actions keep it fast; the report has the UCT path's shape.
  const CommandResult r = run("execute-eval --verb go --model ml --scenarios " + scenarios_ +
                              " --depth 2 --max-actions 10 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto out = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(out.is_object()) << r.out;
  EXPECT_EQ(out["verb"], "go");
  EXPECT_EQ(out["model"], "ml");
  EXPECT_EQ(out["scenarios"], 6);
  EXPECT_EQ(out["per_scenario"].size(), 6u);
  EXPECT_EQ(out["labels"]["success"].get<int>() + out["labels"]["violation"].get<int>() +
                out["labels"]["neither"].get<int>(),
            6);
  EXPECT_GE(out["mean_planning_seconds"].get<double>(), 0.0);
  EXPECT_EQ(out["mean_max_actions"], 10.0);  // the flag's, not the scenes'
  EXPECT_NE(run("execute-eval --verb go --model knn --scenarios " + scenarios_).status, 0);
}

// Without --max-actions, execute runs for the scene's horizon (twice the
// teacher's actions, at least 30; a hard-family go is 3 to 9 m away with the
// agent turned from the place); --max-actions overrides it.
TEST_F(LearnExecute, ExecuteDefaultsToTheScenesHorizonAndTheFlagOverridesIt) {
  const std::string hard = (dir_ / "hard.yaml").string();
  ASSERT_EQ(run("scenarios generate --verb go --family hard --count 2 --seed 4 --out " + hard).status, 0);
  ASSERT_EQ(run("learn --verb go --scenarios " + scenarios_ + " --out " + model_).status, 0);
  const std::string exec = "execute --verb go --model " + model_ + " --scenarios " + hard + " --index 1 --iterations 20 --json";
  const CommandResult scene = run(exec);
  ASSERT_EQ(scene.status, 0) << scene.out;
  const auto a = nlohmann::json::parse(scene.out, nullptr, false);
  ASSERT_TRUE(a.is_object()) << scene.out;
  EXPECT_GE(a["max_actions"].get<int>(), 30);
  EXPECT_EQ(a["max_actions"].get<int>() % 2, 0);  // twice the teacher's actions
  EXPECT_LE(a["actions"].size(), a["max_actions"].get<std::size_t>());
  const CommandResult flag = run(exec + " --max-actions 3");
  ASSERT_EQ(flag.status, 0) << flag.out;
  const auto b = nlohmann::json::parse(flag.out, nullptr, false);
  EXPECT_EQ(b["max_actions"], 3);
  EXPECT_LE(b["actions"].size(), 3u);
  // The family is checked; the hard file differs from the teacher one.
  EXPECT_NE(run("scenarios generate --verb go --family easy --count 1").status, 0);
  EXPECT_NE(run("scenarios generate --verb go --family hard --count 2 --seed 4").out,
            run("scenarios generate --verb go --count 2 --seed 4").out);
}

TEST_F(LearnExecute, AnMlModelWithTheWrongPlannerOrFlagsIsAClearError) {
  const std::string ml = (dir_ / "go-ml.json").string();
  ASSERT_EQ(run("learn --verb go --model ml --scenarios " + scenarios_ + " --out " + ml).status, 0);
  EXPECT_EQ(run("execute --verb go --model " + ml + " --scenarios " + scenarios_ + " --planner uct").status, 2);
  EXPECT_EQ(run("execute --verb go --model " + ml + " --scenarios " + scenarios_ + " --iterations 50").status, 2);
  EXPECT_NE(run("execute --verb go --model " + ml + " --scenarios " + scenarios_ + " --depth 0").status, 0);
  EXPECT_NE(run("learn --verb go --model knn --scenarios " + scenarios_ + " --out " + ml).status, 0);
  // A file of kind ml without its "ml" member.
  const std::string broken = (dir_ / "broken.json").string();
  std::ofstream(broken) << R"({"format":"verbd.verb-model/1","verb":"go","kind":"ml"})";
  EXPECT_EQ(run("execute --verb go --model " + broken + " --scenarios " + scenarios_).status, 1);
}

}  // namespace
