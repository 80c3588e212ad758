// Teacher demonstrations: the replay labels of the original teaching
// scenarios (../shared/data/teacher/ww2d), and the scripted teacher policy
// on generated scenarios.
#include "core/sim/teacher.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "core/sim/generator.h"
#include "core/sim/scenario_yaml.h"
#include "core/sim/validators.h"

namespace verbd::sim {
namespace {

std::string teacher_dir() { return std::string(VERBD_SHARED_DATA) + "/teacher/ww2d"; }

Verdict replay_label(const Scenario& s, const std::string& verb) {
  auto scene = make_scene(s);
  EXPECT_TRUE(scene.ok());
  SymbolTable symbols;
  const RelationExtractor ex(scene->objects, symbols);
  std::vector<Action> actions;
  for (const ScriptedAction& a : s.actions) actions.push_back(a.action);
  const Trajectory t = replay(*scene, ex, actions);
  auto v = validate(verb, t.states(), symbols, *bind_roles(s, verb));
  EXPECT_TRUE(v.ok());
  return *v;
}

// The label of every original scenario when its action list is replayed
// here. Violations are documented in README (the avoid scripts expect an
// enemy that keeps its heading; here it turns towards the place as
// DESIGN.md specifies, and crosses the person's path).
TEST(TeacherReplay, EveryOriginalScenariosLabel) {
  if (!std::filesystem::exists(teacher_dir())) {
    GTEST_SKIP() << "teacher data not found at " << teacher_dir() << " (set VERBD_SHARED_DATA)";
  }
  const std::map<std::string, std::vector<Label>> expected = [] {
    constexpr Label S = Label::kSuccess, V = Label::kViolation;
    std::map<std::string, std::vector<Label>> m;
    m["go"] = std::vector<Label>(12, S);
    m["go_via"] = std::vector<Label>(15, S);
    m["follow"] = std::vector<Label>(10, S);
    m["intercept"] = std::vector<Label>(13, S);
    m["meet"] = std::vector<Label>(10, S);
    m["avoid"] = {V, S, S, V, S, S, S, V, S, V, S, S, S, S, S, S, V, V, V, V};
    return m;
  }();
  for (const auto& [verb, labels] : expected) {
    auto scenarios = load_scenarios(teacher_dir() + "/" + verb + ".yaml");
    ASSERT_TRUE(scenarios.ok()) << scenarios.error().describe();
    ASSERT_EQ(scenarios->size(), labels.size()) << verb;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      EXPECT_EQ((*scenarios)[i].verb, verb);
      EXPECT_EQ(label_name(replay_label((*scenarios)[i], verb).label), std::string(label_name(labels[i])))
          << verb << ".yaml#" << i;
    }
  }
}

TEST(TeacherReplay, TheAvoidFileMissingCommasAreRecovered) {
  const std::string path = teacher_dir() + "/avoid.yaml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "teacher data not found at " << path;
  auto scenarios = load_scenarios(path);
  ASSERT_TRUE(scenarios.ok());
  std::size_t warned = 0;
  for (const Scenario& s : *scenarios) warned += s.warnings.size();
  EXPECT_EQ(warned, 2u);
  EXPECT_EQ((*scenarios)[0].actions.size(), 19u);
  EXPECT_EQ((*scenarios)[16].actions.size(), 19u);
}

// The scripted teacher over generated scenarios (the full 200-per-verb
// measurement is `verbd simulate --all --teacher`, see README).
TEST(TeacherPolicy, SucceedsOnGeneratedScenarios) {
  init_physics();
  constexpr std::size_t kCount = 40;
  for (const VerbInfo& v : verbs()) {
    auto scenarios = generate_scenarios(v.name, kCount, 1);
    ASSERT_TRUE(scenarios.ok());
    std::size_t successes = 0;
    for (const Scenario& s : *scenarios) {
      auto scene = make_scene(s);
      ASSERT_TRUE(scene.ok());
      SymbolTable symbols;
      const RelationExtractor ex(scene->objects, symbols);
      const auto binding = bind_roles(s, v.name);
      ASSERT_TRUE(binding.has_value());
      auto t = demonstrate(*scene, v.name, *binding, ex);
      ASSERT_TRUE(t.ok());
      auto verdict = validate(v.name, t->states(), symbols, *binding);
      ASSERT_TRUE(verdict.ok());
      if (verdict->label == Label::kSuccess) ++successes;
      EXPECT_LE(t->steps.size(), kTeacherMaxActions + 1);
    }
    EXPECT_EQ(successes, kCount) << v.name;  // 200/200 per verb for seeds 1 and 2
  }
}

// The hard family is solvable: the generator redraws a layout the teacher
// does not solve, and here every scenario it gave is checked again the way
// a user would (demonstrate, then validate), over three seeds.
TEST(TeacherPolicy, SucceedsOnEveryHardScenario) {
  init_physics();
  for (const VerbInfo& v : verbs()) {
    for (std::uint64_t seed : {1ull, 2ull, 3ull}) {
      auto scenarios = generate_scenarios(v.name, 8, seed, ScenarioFamily::kHard);
      ASSERT_TRUE(scenarios.ok());
      for (const Scenario& s : *scenarios) {
        auto scene = make_scene(s);
        ASSERT_TRUE(scene.ok());
        SymbolTable symbols;
        const RelationExtractor ex(scene->objects, symbols);
        const auto binding = *bind_roles(s, v.name);
        auto t = demonstrate(*scene, v.name, binding, ex);
        ASSERT_TRUE(t.ok());
        EXPECT_EQ(validate(v.name, t->states(), symbols, binding)->label, Label::kSuccess) << s.source;
      }
    }
  }
}

TEST(TeacherPolicy, SucceedsOnEveryOriginalLayout) {
  if (!std::filesystem::exists(teacher_dir())) GTEST_SKIP() << "teacher data not found at " << teacher_dir();
  for (const VerbInfo& v : verbs()) {
    auto scenarios = load_scenarios(teacher_dir() + "/" + v.name + ".yaml");
    ASSERT_TRUE(scenarios.ok());
    ASSERT_GE(scenarios->size(), 10u) << v.name;  // every teacher file holds 10 to 20 layouts
    for (const Scenario& s : *scenarios) {
      auto scene = make_scene(s);
      SymbolTable symbols;
      const RelationExtractor ex(scene->objects, symbols);
      const auto binding = *bind_roles(s, v.name);
      auto t = demonstrate(*scene, v.name, binding, ex);
      EXPECT_EQ(validate(v.name, t->states(), symbols, binding)->label, Label::kSuccess) << s.source;
    }
  }
}

// A demonstration written as YAML (as `verbd scenarios generate` does) and
// replayed from the file repeats the teacher's episode bit for bit.
TEST(TeacherPolicy, WrittenDemonstrationsReplayExactly) {
  auto scenarios = generate_scenarios("avoid", 6, 9);
  ASSERT_TRUE(scenarios.ok());
  std::vector<WorldSnapshot> finals;
  for (Scenario& s : *scenarios) {
    auto scene = make_scene(s);
    SymbolTable symbols;
    const RelationExtractor ex(scene->objects, symbols);
    auto t = demonstrate(*scene, "avoid", *bind_roles(s, "avoid"), ex);
    for (const Action a : t->actions()) s.actions.push_back({"person", a});
    finals.push_back(t->steps.back().snapshot);
  }
  auto back = parse_scenarios_yaml(scenarios_to_yaml(*scenarios), "demo.yaml", "");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  for (std::size_t i = 0; i < back->size(); ++i) {
    auto scene = make_scene((*back)[i]);
    SymbolTable symbols;
    const RelationExtractor ex(scene->objects, symbols);
    std::vector<Action> actions;
    for (const ScriptedAction& a : (*back)[i].actions) actions.push_back(a.action);
    EXPECT_EQ(replay(*scene, ex, actions).steps.back().snapshot, finals[i]) << i;
  }
}

TEST(TeacherPolicy, IsDeterministic) {
  auto s = generate_scenario("follow", 5, 2);
  auto scene = make_scene(*s);
  SymbolTable a, b;
  const RelationExtractor ea(scene->objects, a), eb(scene->objects, b);
  const auto binding = *bind_roles(*s, "follow");
  auto ta = demonstrate(*scene, "follow", binding, ea), tb = demonstrate(*scene, "follow", binding, eb);
  ASSERT_EQ(ta->steps.size(), tb->steps.size());
  EXPECT_EQ(ta->actions(), tb->actions());
  EXPECT_EQ(ta->steps.back().snapshot, tb->steps.back().snapshot);
}

TEST(TeacherPolicy, ErrorsForUnknownVerbOrBinding) {
  auto s = generate_scenario("go", 1, 0);
  auto scene = make_scene(*s);
  EXPECT_FALSE(TeacherPolicy::make(*scene, "dance", {}).ok());
  EXPECT_FALSE(TeacherPolicy::make(*scene, "go", {{"agent", "person"}, {"place", "nowhere"}}).ok());
}

}  // namespace
}  // namespace verbd::sim
