// The recognition experiment on generated scenarios (no data needed) and,
// when present, on the original teaching scenarios.
#include "core/teach/recognize_eval.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/states.h"

namespace verbd {
namespace {

TEST(RecognizeEval, LearningCurveOnGeneratedScenariosIsWellFormedAndDeterministic) {
  SymbolTable symbols;
  auto demos = teacher_demonstrations("generated", {"go", "go_via", "intercept"}, symbols, 6, 3);
  ASSERT_TRUE(demos.ok()) << demos.error().describe();
  // Every generated scenario gives a demonstration or a reason it was skipped.
  EXPECT_EQ(demos->by_verb.at("go").size() + demos->by_verb.at("go_via").size() +
                demos->by_verb.at("intercept").size() + demos->skipped.size(),
            18u);
  RecognizeEvalOptions o;
  o.verb = "go";
  o.trajectories = 3;
  auto r = recognize_eval(*demos, symbols, o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->per_k.size(), static_cast<std::size_t>(r->demonstrations - 1));
  for (const auto& p : r->per_k) {
    for (double x : {p.precision, p.recall, p.f1}) {
      EXPECT_GE(x, 0.0);
      EXPECT_LE(x, 1.0);
    }
    EXPECT_GE(p.f1_se, 0.0);
  }
  // go_via demonstrations are go's too: the gold labels make them positives,
  // and a go model learned from a few demonstrations finds them.
  EXPECT_GT(r->per_k.back().f1, 0.5);
  auto again = recognize_eval(*demos, symbols, o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(to_json(*again), to_json(*r));
  o.model = VfsmKind::kCore;
  EXPECT_TRUE(recognize_eval(*demos, symbols, o).ok());
}

TEST(RecognizeEval, RejectsUnknownVerbsAndTooFewDemonstrations) {
  SymbolTable symbols;
  auto demos = teacher_demonstrations("generated", {"go"}, symbols, 1, 1);
  ASSERT_TRUE(demos.ok());
  RecognizeEvalOptions o;
  o.verb = "fly";
  EXPECT_FALSE(recognize_eval(*demos, symbols, o).ok());
  o.verb = "go";
  EXPECT_FALSE(recognize_eval(*demos, symbols, o).ok());  // one demonstration
  EXPECT_FALSE(teacher_demonstrations("/nonexistent", {"go"}, symbols).ok());
}

TEST(RecognizeEval, AnUnseenContactRejectsUnlessItIsTheScene) {
  // go_via's machine: touch the waypoint, then the place. No training trace
  // had the waypoint on the place. A case where it lies on the place at
  // every step (the scene) is recognized; one where the agent drags it
  // onto the place on the way is not: that contact was done, and no
  // demonstration did it.
  SymbolTable symbols;
  auto S = [&](std::initializer_list<const char*> names) { return testing::state_of(symbols, names); };
  const Vfsm machine = Vfsm::from_paths({{S({"Collision(agent,waypoint)"}), S({"Collision(agent,place)"})}});
  const std::vector<Pmts> training = {{S({}), S({"Collision(agent,waypoint)"}), S({"Collision(agent,place)"})}};
  RecognitionCase scene, done;
  scene.bindable = done.bindable = true;
  scene.gold = done.gold = true;
  scene.lifted = {S({"Collision(waypoint,place)"}), S({"Collision(waypoint,place)", "Collision(agent,waypoint)"}),
                  S({"Collision(waypoint,place)", "Collision(agent,place)"})};
  done.lifted = {S({}), S({"Collision(waypoint,place)", "Collision(agent,waypoint)"}),
                 S({"Collision(waypoint,place)", "Collision(agent,place)"})};
  const std::vector<std::string> forbid = {"Collision"};
  EXPECT_DOUBLE_EQ(score_recognition(machine, training, {&scene}, "go_via", forbid, symbols).recall, 1.0);
  EXPECT_DOUBLE_EQ(score_recognition(machine, training, {&done}, "go_via", forbid, symbols).recall, 0.0);
  EXPECT_DOUBLE_EQ(score_recognition(machine, training, {&done}, "go_via", {}, symbols).recall, 1.0);
}

// The teacher's demonstrations of the original scenarios, read once for
// the tests below; they skip when the authors' data is absent.
class OriginalScenarios : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string dir = std::string(VERBD_SHARED_DATA) + "/teacher/ww2d";
    if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "authors' data not found at " << dir;
    auto d = teacher_demonstrations(dir, kExperimentVerbs, symbols);
    ASSERT_TRUE(d.ok()) << d.error().describe();
    demos = std::move(d).value();
  }
  SymbolTable symbols;
  DemonstrationSet demos;
};

TEST_F(OriginalScenarios, ForbiddenContactsLiftAvoidsPrecision) {
  RecognizeEvalOptions o;
  o.verb = "avoid";
  o.trajectories = 4;
  const auto with = recognize_eval(demos, symbols, o);
  o.forbid_relations.clear();  // the paper's recognizer
  const auto without = recognize_eval(demos, symbols, o);
  ASSERT_TRUE(with.ok() && without.ok());
  // Positive-only machines accept intercept demonstrations (the agent
  // touches the enemy) as avoids; the unseen Collision(agent,enemy) rejects
  // them. Recall stays: no avoid demonstration touches the enemy.
  EXPECT_GT(with->per_k.back().precision, without->per_k.back().precision);
  EXPECT_GE(with->per_k.back().recall, without->per_k.back().recall);
  EXPECT_GT(with->per_k.back().f1, 0.9);
}

TEST_F(OriginalScenarios, GoIsRecognizedPerfectly) {
  RecognizeEvalOptions o;
  o.verb = "go";
  o.trajectories = 5;
  auto r = recognize_eval(demos, symbols, o);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r->per_k.back().f1, 1.0);
}

}  // namespace
}  // namespace verbd
