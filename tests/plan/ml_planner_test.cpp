// The ML baseline's look-ahead planner, on an obstacle-free go scenario (no
// data needed). Depths 1–3 keep most tests fast (a depth-3 decision
// simulates 819 steps, depth 4 7380); one episode runs at the paper's 4.
#include "core/plan/ml_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/recognize/recognizer.h"
#include "core/sim/action.h"
#include "core/sim/trajectory.h"
#include "core/teach/demonstrations.h"
#include "support/open_field.h"
#include "support/go_demonstrations.h"

namespace verbd {
namespace {

const RoleBinding kGo = {{"agent", "person"}, {"place", "place"}};

using verbd::testing::open_field;  // the place 2 m ahead

// The lifted trace of playing `actions` in the open field.
Pmts played(const std::vector<sim::Action>& actions, SymbolTable& symbols) {
  const sim::Scene scene = sim::make_scene(open_field()).value();
  const sim::RelationExtractor extractor(scene.objects, symbols);
  return lift_trace(sim::replay(scene, extractor, actions).states(), kGo, symbols);
}

double likelihood_of(const Execution& ex, const MlModel& m, SymbolTable& symbols) {
  return m.log_likelihood(lift_trace(ex.trajectory.states(), kGo, symbols));
}

// The Euclidean distance of the person from the place at a step.
double distance_to_place(const sim::TrajectoryStep& s) {
  return std::hypot(s.objects[0].x - s.objects[1].x, s.objects[0].y - s.objects[1].y);
}

const sim::Action kForward{sim::Action::kForward};

TEST(MlPlanner, ChoosesThePathThatReproducesTheModelsTrace) {
  // Fitted on one trace (3 × forward): its fractions are the means, so that
  // path scores the highest likelihood there is; the look-ahead must find it.
  sim::init_physics();
  SymbolTable symbols;
  const Pmts trace = played({kForward, kForward, kForward}, symbols);
  const MlModel model = MlModel::fit({trace});
  MlPlanOptions o;
  o.depth = 3;
  o.max_actions = 3;
  auto ex = execute_ml(open_field(), "go", kGo, model, symbols, o);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  // Forward first; the person then glides on, so forward and rest give the
  // same relations and the tie goes to the lower action index (rest).
  ASSERT_EQ(ex->trajectory.actions().size(), 3u);
  EXPECT_EQ(ex->trajectory.actions()[0], kForward);
  EXPECT_DOUBLE_EQ(likelihood_of(*ex, model, symbols), model.log_likelihood(trace));
  EXPECT_FALSE(ex->accepted);
  EXPECT_FALSE(ex->violated);
  // Leaves: 9^3, then 9^2 and 9 as the horizon shortens the look-ahead.
  EXPECT_EQ(ex->simulations, 729 + 81 + 9);
  EXPECT_EQ(ex->transitions, (9 + 81 + 729) + (9 + 81) + 9);
}

TEST(MlPlanner, StopsWhenNoExtensionImprovesTheLikelihood) {
  // Fitted on the start state alone: the trace as it stands has every
  // fraction at its mean, and no extension can do better.
  sim::init_physics();
  SymbolTable symbols;
  const MlModel model = MlModel::fit({played({}, symbols)});
  MlPlanOptions o;
  o.depth = 2;
  auto ex = execute_ml(open_field(), "go", kGo, model, symbols, o);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  EXPECT_EQ(ex->trajectory.steps.size(), 1u);  // the start only
  EXPECT_EQ(ex->simulations, 81);             // one look-ahead, then the stop
  EXPECT_FALSE(ex->cancelled);
}

// An ML go model fitted on the teacher's demonstrations of 8 generated go
// scenarios (seed 5), lifted as learning lifts them.
struct GoModel {
  SymbolTable symbols;
  MlModel model;
  GoModel() {
    model = MlModel::fit(testing::lifted_go_demonstrations(symbols));
  }
};

TEST(MlPlanner, MovesTheAgentTowardThePlaceAndRaisesTheLikelihood) {
  GoModel m;
  MlPlanOptions o;  // the paper's depth 4: depth 2 stops short, gliding
  auto ex = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  ASSERT_GE(ex->trajectory.steps.size(), 2u);
  EXPECT_LT(distance_to_place(ex->trajectory.steps.back()), distance_to_place(ex->trajectory.steps.front()));
  EXPECT_EQ(ex->verdict.label, Label::kSuccess);
  EXPECT_LT(ex->trajectory.steps.size(), 31u);  // stopped by itself before the horizon
  // The executed trace is likelier under the model than its start.
  const Pmts lifted = lift_trace(ex->trajectory.states(), kGo, m.symbols);
  const double start = m.model.log_likelihood(Pmts(lifted.begin(), lifted.begin() + 1));
  EXPECT_GT(m.model.log_likelihood(lifted), start);
}

TEST(MlPlanner, IsDeterministicForAnyThreadCount) {
  GoModel m;
  MlPlanOptions o;
  o.depth = 2;
  o.max_actions = 8;
  auto a = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o);
  auto b = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o);
  o.threads = 2;
  auto c = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->trajectory.actions(), b->trajectory.actions());
  EXPECT_EQ(a->trajectory.actions(), c->trajectory.actions());
  EXPECT_EQ(a->trajectory.steps.back().snapshot, c->trajectory.steps.back().snapshot);
  EXPECT_EQ(a->simulations, c->simulations);
  EXPECT_EQ(a->transitions, c->transitions);
}

TEST(MlPlanner, CancelStopsBeforeTheFirstAction) {
  GoModel m;
  std::atomic<bool> cancel{true};
  auto ex = execute_ml(open_field(), "go", kGo, m.model, m.symbols, MlPlanOptions{}, &cancel);
  ASSERT_TRUE(ex.ok());
  EXPECT_TRUE(ex->cancelled);
  EXPECT_EQ(ex->trajectory.steps.size(), 1u);
}

TEST(MlPlanner, CancelDuringTheLookAheadStopsIt) {
  GoModel m;
  std::atomic<bool> cancel{false};
  MlPlanOptions o;
  o.depth = 3;
  // Cancels after the first executed action: the second look-ahead stops.
  auto ex = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o, &cancel,
                       [&](std::int32_t done, std::int32_t) {
                         if (done == 1) cancel = true;
                       });
  ASSERT_TRUE(ex.ok());
  EXPECT_TRUE(ex->cancelled);
  EXPECT_EQ(ex->trajectory.steps.size(), 2u);
}

TEST(MlPlanner, ReportsEachStepAndProgressAfterEachAction) {
  GoModel m;
  MlPlanOptions o;
  o.depth = 1;
  o.max_actions = 5;
  std::vector<sim::Action> stepped;
  o.on_step = [&](const sim::TrajectoryStep& s) { stepped.push_back(s.action); };
  std::vector<std::int32_t> done;
  auto ex = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o, nullptr,
                       [&](std::int32_t d, std::int32_t n) {
                         EXPECT_EQ(n, 5);
                         done.push_back(d);
                       });
  ASSERT_TRUE(ex.ok());
  ASSERT_EQ(done.size() + 1, ex->trajectory.steps.size());
  for (std::size_t i = 0; i < done.size(); ++i) EXPECT_EQ(done[i], static_cast<std::int32_t>(i + 1));
  EXPECT_EQ(stepped, ex->trajectory.actions());
}

TEST(MlPlanner, AVerbWithoutAValidatorIsPlannedAndLabelledNeither) {
  GoModel m;
  MlPlanOptions o;
  o.depth = 2;
  o.max_actions = 4;
  auto ex = execute_ml(open_field(), "approach", kGo, m.model, m.symbols, o);
  ASSERT_TRUE(ex.ok()) << ex.error().describe();
  EXPECT_GE(ex->trajectory.steps.size(), 2u);
  EXPECT_EQ(ex->verdict.label, Label::kNeither);
}

TEST(MlPlanner, BadInputIsAnErrorNamingTheField) {
  GoModel m;
  auto unknown = execute_ml(open_field(), "go", {{"agent", "r2"}, {"place", "place"}}, m.model, m.symbols, {});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().where, "binding.agent");
  auto unbound = execute_ml(open_field(), "go", {{"agent", "person"}}, m.model, m.symbols, {});
  ASSERT_FALSE(unbound.ok());
  EXPECT_EQ(unbound.error().where, "binding.place");
  auto stray = execute_ml(open_field(), "go", {{"agent", "person"}, {"place", "place"}, {"leader", "ghost"}},
                          m.model, m.symbols, {});
  ASSERT_FALSE(stray.ok());
  EXPECT_EQ(stray.error().where, "binding.leader");
  MlPlanOptions o;
  o.depth = 0;
  auto depth = execute_ml(open_field(), "go", kGo, m.model, m.symbols, o);
  ASSERT_FALSE(depth.ok());
  EXPECT_EQ(depth.error().where, "depth");
}

}  // namespace
}  // namespace verbd
