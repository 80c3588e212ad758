// Scenario files: the teacher YAML format (units, errors naming file,
// document and field, the missing-comma recovery), the JSON form, role
// binding, and the action bits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/sim/action.h"
#include "core/sim/scenario.h"
#include "core/sim/scenario_yaml.h"

namespace verbd::sim {
namespace {

const char* kTwoDocs = R"(---
start:
  - name: person
    className: agent
    attributes: {x: 50, y: 55, heading: -3, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.25}
  - name: place
    className: obstacle
    attributes: {x: 45, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.5}
actions: [person 0100, person 1000,
          person 0001]
---
start:
  - name: person
    className: agent
    attributes: {x: 10, y: 10}
actions: []
)";

TEST(Actions, NineValidActionsAndTheirBits) {
  EXPECT_EQ(all_actions().size(), 9u);
  for (const Action a : all_actions()) {
    EXPECT_TRUE(a.valid());
    auto back = parse_action(a.str());
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, a);
  }
  EXPECT_TRUE(parse_action("1000")->forward());
  EXPECT_TRUE(parse_action("0100")->left());
  EXPECT_TRUE(parse_action("0010")->right());
  EXPECT_TRUE(parse_action("0001")->back());
  EXPECT_TRUE(parse_action("1100").ok());
  EXPECT_TRUE(parse_action("0101").ok());
}

TEST(Actions, ExcludedAndMalformed) {
  EXPECT_FALSE(parse_action("1001").ok());  // F+B
  EXPECT_FALSE(parse_action("0110").ok());  // L+R
  EXPECT_FALSE(parse_action("100").ok());
  EXPECT_FALSE(parse_action("10a0").ok());
  EXPECT_NE(parse_action("1001").error().message.find("forward and back"), std::string::npos);
}

TEST(ScenarioYaml, ReadsDocumentsInTeacherUnits) {
  auto r = parse_scenarios_yaml(kTwoDocs, "test.yaml", "go");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->size(), 2u);
  const Scenario& s = (*r)[0];
  EXPECT_EQ(s.verb, "go");
  EXPECT_EQ(s.source, "test.yaml#0");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_DOUBLE_EQ(s.objects[0].start.x, 10.0);
  EXPECT_DOUBLE_EQ(s.objects[0].start.y, 11.0);
  EXPECT_DOUBLE_EQ(s.objects[0].start.heading, -3 * std::numbers::pi / 4);
  EXPECT_EQ(s.objects[1].cls, ObjectClass::kObstacle);
  EXPECT_DOUBLE_EQ(s.objects[1].radius, 0.5);
  ASSERT_EQ(s.actions.size(), 3u);
  EXPECT_EQ(s.actions[0].agent, "person");
  EXPECT_TRUE(s.actions[0].action.left());
  EXPECT_TRUE(s.actions[2].action.back());
  EXPECT_TRUE(s.warnings.empty());
  // Defaults: radius by class, heading 0.
  EXPECT_DOUBLE_EQ((*r)[1].objects[0].radius, kAgentRadius);
  EXPECT_TRUE((*r)[1].actions.empty());
}

TEST(ScenarioYaml, MissingCommaIsRecoveredWithAWarning) {
  const std::string text = R"(
start:
  - name: person
    className: agent
    attributes: {x: 50, y: 50}
actions: [person 1000, person 1000
          person 0010, person 0100]
)";
  auto r = parse_scenarios_yaml(text, "avoid.yaml", "avoid");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  const Scenario& s = (*r)[0];
  ASSERT_EQ(s.actions.size(), 4u);
  EXPECT_TRUE(s.actions[1].action.forward());
  EXPECT_TRUE(s.actions[2].action.right());
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("avoid.yaml: document 0: actions[1]"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("missing comma"), std::string::npos);
}

struct BadCase {
  const char* name;
  const char* text;
  const char* where;    // expected Error::where
  const char* message;  // a fragment of the message
};

class ScenarioYamlErrors : public ::testing::TestWithParam<BadCase> {};

TEST_P(ScenarioYamlErrors, NameFileDocumentAndField) {
  auto r = parse_scenarios_yaml(GetParam().text, "bad.yaml", "go");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, GetParam().where) << r.error().describe();
  EXPECT_NE(r.error().message.find(GetParam().message), std::string::npos) << r.error().describe();
}

const char* kGood = "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, ScenarioYamlErrors,
    ::testing::Values(
        BadCase{"NotANumber",
                "---\nstart: []\n---\nstart:\n  - name: person\n    className: agent\n    attributes: {x: abc, y: 5}\n",
                "bad.yaml: document 0: start", "at least one object"},
        BadCase{"XNotANumberInSecondDocument",
                "---\nstart:\n  - {name: a, className: agent, attributes: {x: 5, y: 5}}\n---\nstart:\n  - name: "
                "person\n    className: agent\n    attributes: {x: abc, y: 5}\n",
                "bad.yaml: document 1: start[0].attributes.x", "expected a number, got 'abc'"},
        BadCase{"MissingY", "start:\n  - name: person\n    className: agent\n    attributes: {x: 5}\n",
                "bad.yaml: document 0: start[0].attributes.y", "required number"},
        BadCase{"UnknownClass", "start:\n  - name: person\n    className: robot\n    attributes: {x: 5, y: 5}\n",
                "bad.yaml: document 0: start[0].className", "unknown className 'robot'"},
        BadCase{"MissingName", "start:\n  - className: agent\n    attributes: {x: 5, y: 5}\n",
                "bad.yaml: document 0: start[0].name", "required string"},
        BadCase{"NoStart", "actions: [person 1000]\n", "bad.yaml: document 0: start", "required list"},
        BadCase{"BadBits",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\nactions: [person 1001]\n",
                "bad.yaml: document 0: actions[0]", "forward and back"},
        BadCase{"UnknownAgent",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\nactions: [robot 1000]\n",
                "bad.yaml: document 0: actions[0].agent", "no object named 'robot'"},
        BadCase{"OddTokens",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\nactions: [person]\n",
                "bad.yaml: document 0: actions[0]", "expected 'agent FLRB'"},
        BadCase{"OutsideTheRoom",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 500, y: 50}\n",
                "bad.yaml: document 0: start[0].attributes.x", "outside the 25 m room"},
        BadCase{"HugeTurnRate",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50, vtheta: 1e39}\n",
                "bad.yaml: document 0: start[0].attributes.vtheta", "must be between -100 and 100 rad/s"},
        BadCase{"DuplicateName",
                "start:\n  - {name: a, className: agent, attributes: {x: 5, y: 5}}\n  - {name: a, className: "
                "agent, attributes: {x: 9, y: 5}}\n",
                "bad.yaml: document 0: start[1].name", "duplicate object name"},
        BadCase{"UnknownVerb", "verb: dance\nstart:\n  - {name: a, className: agent, attributes: {x: 5, y: 5}}\n",
                "bad.yaml: document 0: verb", "unknown verb"},
        BadCase{"SyntaxError", "start: [\n  - {name: a\n", "bad.yaml:2:3", "YAML syntax error"},
        BadCase{"NotAMapping", "- just\n- a list\n", "bad.yaml: document 0", "expected a mapping"},
        // Issue #17: a byte that is not UTF-8 is an error naming its line and column, not a crash later.
        BadCase{"InvalidUtf8InAName",
                "start:\n  - name: pers\xFFon\n    className: agent\n    attributes: {x: 50, y: 50}\n",
                "bad.yaml:2:15", "invalid UTF-8 (byte 0xFF)"},
        BadCase{"TruncatedUtf8InActions",
                "start:\n  - name: person\n    className: agent\n    attributes: {x: 50, y: 50}\nactions: [person \xC3]\n",
                "bad.yaml:5:18", "invalid UTF-8 (byte 0xC3)"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

TEST(ScenarioYaml, MissingFileIsAnError) {
  auto r = load_scenarios("/nonexistent/go.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "/nonexistent/go.yaml");
}

TEST(ScenarioYaml, TrailingSeparatorIsNotADocument) {
  auto r = parse_scenarios_yaml(std::string(kGood) + "---\n", "t.yaml", "");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->size(), 1u);
}

TEST(ScenarioYaml, WriteThenReadGivesTheSameScenarios) {
  auto r = parse_scenarios_yaml(kTwoDocs, "test.yaml", "go");
  ASSERT_TRUE(r.ok());
  const std::string text = scenarios_to_yaml(*r);
  auto back = parse_scenarios_yaml(text, "test.yaml", "");
  ASSERT_TRUE(back.ok()) << back.error().describe() << "\n" << text;
  ASSERT_EQ(back->size(), r->size());
  for (std::size_t i = 0; i < r->size(); ++i) {
    EXPECT_EQ((*back)[i].verb, "go");
    ASSERT_EQ((*back)[i].objects.size(), (*r)[i].objects.size());
    for (std::size_t k = 0; k < (*r)[i].objects.size(); ++k) {
      EXPECT_EQ((*back)[i].objects[k].start, (*r)[i].objects[k].start);
      EXPECT_EQ((*back)[i].objects[k].radius, (*r)[i].objects[k].radius);
    }
    ASSERT_EQ((*back)[i].actions.size(), (*r)[i].actions.size());
  }
}

TEST(ScenarioJson, RoundTripAndErrors) {
  auto r = parse_scenarios_yaml(kTwoDocs, "test.yaml", "go");
  ASSERT_TRUE(r.ok());
  const nlohmann::json j = scenario_to_json((*r)[0]);
  auto back = scenario_from_json(j);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->objects[0].start, (*r)[0].objects[0].start);
  EXPECT_EQ(back->actions.size(), 3u);

  nlohmann::json bad = j;
  bad["objects"][1]["x"] = "far";
  auto e1 = scenario_from_json(bad);
  ASSERT_FALSE(e1.ok());
  EXPECT_EQ(e1.error().where, "objects[1].x");
  bad = j;
  bad["actions"][2] = "person 11";
  auto e2 = scenario_from_json(bad);
  ASSERT_FALSE(e2.ok());
  EXPECT_EQ(e2.error().where, "actions[2]");
  EXPECT_FALSE(scenario_from_json(nlohmann::json::array()).ok());
  bad = j;
  bad.erase("objects");
  EXPECT_EQ(scenario_from_json(bad).error().where, "objects");
}

TEST(BindRoles, ByTheTeacherFilesNames) {
  Scenario s;
  s.objects = {{"person", ObjectClass::kAgent, {5, 5, 0, 0, 0, 0}, 0.25},
               {"enemy", ObjectClass::kAgent, {7, 5, 0, 0, 0, 0}, 0.25},
               {"place", ObjectClass::kObstacle, {9, 5, 0, 0, 0, 0}, 0.5}};
  EXPECT_EQ(*bind_roles(s, "intercept"),
            (RoleBinding{{"agent", "person"}, {"enemy", "enemy"}, {"place", "place"}}));
  EXPECT_EQ(*bind_roles(s, "meet"), (RoleBinding{{"agent", "person"}, {"other", "enemy"}, {"place", "place"}}));
  EXPECT_FALSE(bind_roles(s, "go_via").has_value());  // no waypoint
  EXPECT_FALSE(bind_roles(s, "dance").has_value());
  EXPECT_EQ(*bind_roles(s, "go"), (RoleBinding{{"agent", "person"}, {"place", "place"}}));
}

TEST(BindRoles, TheActingAgentIsTheAgentRole) {
  Scenario s;
  s.objects = {{"r2", ObjectClass::kAgent, {5, 5, 0, 0, 0, 0}, 0.25},
               {"c3po", ObjectClass::kAgent, {7, 5, 0, 0, 0, 0}, 0.25},
               {"dock", ObjectClass::kObstacle, {9, 5, 0, 0, 0, 0}, 0.5}};
  s.actions = {{"c3po", Action{Action::kForward}}};
  EXPECT_EQ(*bind_roles(s, "follow"), (RoleBinding{{"agent", "c3po"}, {"leader", "r2"}, {"place", "dock"}}));
}

}  // namespace
}  // namespace verbd::sim
