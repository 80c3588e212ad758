// The teaching protocol on generated scenarios (no data needed): the
// teaching step's three outcomes, one step end to end, and whole learning
// trajectories for the Verb FSM models and the ML baseline.
#include "core/teach/teaching.h"

#include <gtest/gtest.h>

#include <set>

#include "core/recognize/recognizer.h"
#include "core/sim/validators.h"

namespace verbd {
namespace {

// Few planner iterations and a short generalization check keep these fast.
TeachingOptions quick_options() {
  TeachingOptions o;
  o.execute.uct.iterations = 40;
  o.ml.depth = 2;
  o.generalization = 2;
  o.generalization_seed = 7;
  o.generalization_offset = 100;
  return o;
}

class Teaching : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    symbols_ = new SymbolTable;
    auto d = teacher_demonstrations("generated", {"go", "go_via", "intercept"}, *symbols_, 4, 5);
    ASSERT_TRUE(d.ok()) << d.error().describe();
    demos_ = new DemonstrationSet(std::move(d).value());
    ASSERT_GE(demos_->by_verb.at("go").size(), 3u);
  }
  static void TearDownTestSuite() {
    delete demos_;
    delete symbols_;
  }
  static const Demonstration& go(std::size_t i) { return demos_->by_verb.at("go").at(i); }
  static RoleBinding binding(const Demonstration& d) { return *sim::bind_roles(d.scenario, "go"); }

  static SymbolTable* symbols_;
  static DemonstrationSet* demos_;
};
SymbolTable* Teaching::symbols_ = nullptr;
DemonstrationSet* Teaching::demos_ = nullptr;

TEST(TeachingNames, ModelsAndTraceUsesRoundTrip) {
  for (const auto& name : kTeachModels) EXPECT_EQ(teach_model_name(*parse_teach_model(name)), name);
  EXPECT_FALSE(parse_teach_model("knn").has_value());
  EXPECT_EQ(trace_use(Label::kSuccess), TraceUse::kPositive);
  EXPECT_EQ(trace_use(Label::kViolation), TraceUse::kNegative);
  EXPECT_EQ(trace_use(Label::kNeither), TraceUse::kDropped);
}

TEST_F(Teaching, ASuccessfulRobotTraceBecomesAPositive) {
  SymbolTable symbols = *symbols_;
  VerbLearner learner("go", TeachModel::kSignature);
  ASSERT_TRUE(learner.positive_machine().empty());
  EXPECT_EQ(learn_from_robot(learner, go(0).trace, binding(go(0)), {Label::kSuccess, 3}, symbols),
            TraceUse::kPositive);
  EXPECT_EQ(learner.positives().size(), 1u);
  EXPECT_TRUE(learner.negatives().empty());
  EXPECT_EQ(learner.teacher_demonstrations(), 0);
  // The machine was relearned: it recognizes the trace it learned.
  EXPECT_FALSE(learner.positive_machine().empty());
  const Pmts lifted = lift_trace(go(0).trace, binding(go(0)), symbols);
  EXPECT_FALSE(recognize(lifted, learner.positive_machine(), nullptr).occurrences.empty());
}

TEST_F(Teaching, AViolatingRobotTraceBecomesANegative) {
  SymbolTable symbols = *symbols_;
  VerbLearner learner("go", TeachModel::kCore);
  ASSERT_GT(go(1).trace.size(), 3u);
  EXPECT_EQ(learn_from_robot(learner, go(1).trace, binding(go(1)), {Label::kViolation, 2}, symbols),
            TraceUse::kNegative);
  EXPECT_TRUE(learner.positives().empty());
  ASSERT_EQ(learner.negatives().size(), 1u);
  // Learned up to the violating step (step 2: three states), not beyond.
  const Pmts lifted = lift_trace(go(1).trace, binding(go(1)), symbols);
  EXPECT_EQ(learner.negatives().back(), Pmts(lifted.begin(), lifted.begin() + 3));
  EXPECT_TRUE(learner.positive_machine().empty());
  EXPECT_FALSE(learner.negative_machine().empty());
}

TEST_F(Teaching, ARobotTraceThatIsNeitherIsDropped) {
  SymbolTable symbols = *symbols_;
  VerbLearner learner("go", TeachModel::kMl);
  EXPECT_EQ(learn_from_robot(learner, go(2).trace, binding(go(2)), {Label::kNeither, 5}, symbols),
            TraceUse::kDropped);
  EXPECT_TRUE(learner.positives().empty());
  EXPECT_TRUE(learner.negatives().empty());
  EXPECT_EQ(learner.ml_model().traces(), 0);
}

TEST_F(Teaching, AStepExecutesLabelsAndLearnsTheTeachersDemonstration) {
  SymbolTable symbols = *symbols_;
  VerbLearner learner("go", TeachModel::kSignature);
  const TeachingOptions o = quick_options();
  // The first step runs with the empty model; the teacher's demonstration
  // is learned afterwards.
  auto first = teach_step(learner, go(0), symbols, o);
  ASSERT_TRUE(first.ok()) << first.error().describe();
  EXPECT_EQ(first->use, trace_use(first->execution.verdict.label));
  EXPECT_EQ(learner.teacher_demonstrations(), 1);
  EXPECT_FALSE(learner.positive_machine().empty());
  // The label is the validator's on the robot's trace.
  auto verdict = sim::validate("go", first->execution.trajectory.states(), symbols, binding(go(0)));
  ASSERT_TRUE(verdict.ok());
  EXPECT_EQ(verdict->label, first->execution.verdict.label);

  auto second = teach_step(learner, go(1), symbols, o);
  ASSERT_TRUE(second.ok()) << second.error().describe();
  EXPECT_EQ(learner.teacher_demonstrations(), 2);
  const std::size_t robot_positives = (first->use == TraceUse::kPositive) + (second->use == TraceUse::kPositive);
  const std::size_t robot_negatives = (first->use == TraceUse::kNegative) + (second->use == TraceUse::kNegative);
  EXPECT_EQ(learner.positives().size(), 2 + robot_positives);
  EXPECT_EQ(learner.negatives().size(), robot_negatives);
}

TEST_F(Teaching, AStepOnAScenarioWithoutTheVerbsRolesIsAnErrorAndChangesNothing) {
  SymbolTable symbols = *symbols_;
  VerbLearner learner("intercept", TeachModel::kSignature);
  auto r = teach_step(learner, go(0), symbols, quick_options());  // go scenarios have no enemy
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("roles"), std::string::npos);
  EXPECT_TRUE(learner.positives().empty());
}

TEST_F(Teaching, ATrajectoryIsWellFormedAndDeterministic) {
  const TeachingOptions o = quick_options();
  auto r = run_trajectory(*demos_, *symbols_, "go", TeachModel::kSignature, trajectory_seed(1, 0), o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->episodes.size(), demos_->by_verb.at("go").size());
  for (std::size_t e = 0; e < r->episodes.size(); ++e) {
    const EpisodeRecord& ep = r->episodes[e];
    EXPECT_EQ(ep.episode, static_cast<std::int32_t>(e));
    EXPECT_FALSE(ep.scenario.empty());
    EXPECT_GE(ep.planning_ms, 0.0);
    if (e == 0) {
      EXPECT_FALSE(ep.f1.has_value()) << "no recognition test before any demonstration";
      continue;
    }
    ASSERT_TRUE(ep.f1 && ep.precision && ep.recall);
    for (double x : {*ep.precision, *ep.recall, *ep.f1}) {
      EXPECT_GE(x, 0.0);
      EXPECT_LE(x, 1.0);
    }
  }
  EXPECT_EQ(r->generalization.scenarios, 2);
  EXPECT_EQ(r->generalization.success + r->generalization.violation + r->generalization.neither, 2);
  // Every scenario is taught once.
  std::set<std::string> seen;
  for (const auto& ep : r->episodes) seen.insert(ep.scenario);
  EXPECT_EQ(seen.size(), r->episodes.size());

  auto again = run_trajectory(*demos_, *symbols_, "go", TeachModel::kSignature, trajectory_seed(1, 0), o);
  ASSERT_TRUE(again.ok());
  for (std::size_t e = 0; e < r->episodes.size(); ++e) {
    EXPECT_EQ(again->episodes[e].scenario, r->episodes[e].scenario);
    EXPECT_EQ(again->episodes[e].label, r->episodes[e].label);
    EXPECT_EQ(again->episodes[e].f1, r->episodes[e].f1);
  }
  EXPECT_EQ(again->generalization.success, r->generalization.success);
}

TEST_F(Teaching, TheMlBaselineHasNoRecognitionTest) {
  const TeachingOptions o = quick_options();
  auto r = run_trajectory(*demos_, *symbols_, "go", TeachModel::kMl, trajectory_seed(1, 1), o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  for (const auto& ep : r->episodes) EXPECT_FALSE(ep.f1.has_value());
  EXPECT_EQ(r->generalization.scenarios, 2);
}

TEST_F(Teaching, RejectsUnknownVerbsAndTooFewDemonstrations) {
  const TeachingOptions o = quick_options();
  EXPECT_FALSE(run_trajectory(*demos_, *symbols_, "meet", TeachModel::kSignature, 1, o).ok());
  DemonstrationSet one;
  one.by_verb["go"].push_back(go(0));
  EXPECT_FALSE(run_trajectory(one, *symbols_, "go", TeachModel::kSignature, 1, o).ok());
}

}  // namespace
}  // namespace verbd
