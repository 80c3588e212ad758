// The one "choose a planner and execute" (core/plan/execute.h): planner
// names, missing models, and that execute_verb runs exactly the planner it
// chose — the same trajectory as calling execute() / execute_ml() directly.
#include "core/plan/execute.h"

#include <gtest/gtest.h>

#include "core/recognize/recognizer.h"
#include "core/sim/trajectory.h"
#include "support/open_field.h"
#include "support/states.h"

namespace verbd {
namespace {

const RoleBinding kGo = {{"agent", "person"}, {"place", "place"}};

TEST(PlannerNames, RoundTripAndRejectOthers) {
  for (const auto& name : kPlannerNames) EXPECT_EQ(planner_name(*parse_planner(name)), name);
  EXPECT_EQ(kPlannerNames.size(), 2u);
  EXPECT_EQ(parse_planner("uct"), PlannerKind::kUct);
  EXPECT_EQ(parse_planner("ml"), PlannerKind::kMl);
  EXPECT_FALSE(parse_planner("UCT").has_value());
  EXPECT_FALSE(parse_planner("").has_value());
}

TEST(ExecuteVerb, AMissingModelIsAnInternalError) {
  SymbolTable symbols;
  PlannerOptions o;
  o.planner = PlannerKind::kUct;
  auto uct = execute_verb(testing::open_field(), "go", kGo, {}, symbols, o);
  ASSERT_FALSE(uct.ok());
  EXPECT_EQ(uct.error().code, ErrorCode::kInternal);
  o.planner = PlannerKind::kMl;
  auto ml = execute_verb(testing::open_field(), "go", kGo, {}, symbols, o);
  ASSERT_FALSE(ml.ok());
  EXPECT_EQ(ml.error().code, ErrorCode::kInternal);
}

TEST(ExecuteVerb, UctIsExecuteWithTheSameSeed) {
  SymbolTable a, b;
  const Vfsm positive = Vfsm::from_paths({{testing::state_of(a, {"Collision(agent,place)"})}});
  b = a;
  PlannerOptions o;
  o.uct.uct.iterations = 60;
  o.uct.uct.seed = 11;
  o.uct.max_actions = 8;  // for execute(); execute_verb reads o.max_actions
  o.max_actions = 8;
  auto via = execute_verb(testing::open_field(3, 1), "go", kGo, {&positive, nullptr, nullptr}, a, o);
  auto direct = execute(testing::open_field(3, 1), "go", kGo, positive, nullptr, b, o.uct);
  ASSERT_TRUE(via.ok()) << via.error().describe();
  ASSERT_TRUE(direct.ok()) << direct.error().describe();
  EXPECT_FALSE(via->trajectory.actions().empty());
  EXPECT_EQ(via->trajectory.actions(), direct->trajectory.actions());
  EXPECT_EQ(via->simulations, direct->simulations);
  EXPECT_EQ(via->verdict.label, direct->verdict.label);
}

TEST(ExecuteVerb, MlIsExecuteMl) {
  sim::init_physics();
  SymbolTable a;
  const sim::Scene scene = sim::make_scene(testing::open_field()).value();
  const sim::RelationExtractor extractor(scene.objects, a);
  const sim::Action fwd{sim::Action::kForward};
  const MlModel model = MlModel::fit({lift_trace(sim::replay(scene, extractor, {fwd, fwd}).states(), kGo, a)});
  SymbolTable b = a;
  PlannerOptions o;
  o.planner = PlannerKind::kMl;
  o.ml.depth = 2;
  o.ml.max_actions = 4;
  o.max_actions = 4;
  auto via = execute_verb(testing::open_field(), "go", kGo, {nullptr, nullptr, &model}, a, o);
  auto direct = execute_ml(testing::open_field(), "go", kGo, model, b, o.ml);
  ASSERT_TRUE(via.ok()) << via.error().describe();
  ASSERT_TRUE(direct.ok()) << direct.error().describe();
  EXPECT_FALSE(via->trajectory.actions().empty());
  EXPECT_EQ(via->trajectory.actions(), direct->trajectory.actions());
  EXPECT_EQ(via->simulations, direct->simulations);
}

}  // namespace
}  // namespace verbd
