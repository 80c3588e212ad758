// parse_scenarios_yaml on the malformed streams that make yaml-cpp 0.7's
// LoadAll loop for ever (jbeder/yaml-cpp#1040), found by the scenario_yaml
// fuzz harness: a syntax error naming the file, never a hang that grows
// memory until the daemon dies (POST /v1/scenarios takes YAML bodies).
#include <gtest/gtest.h>

#include <string>

#include "core/sim/scenario_yaml.h"

namespace verbd::sim {
namespace {

TEST(ScenarioYamlLoop, ALoneCommaIsASyntaxErrorNotAnEndlessLoop) {
  for (const char* text : {",", " ,", "---\n,\n", "start: []\n---\n,"}) {
    auto r = parse_scenarios_yaml(text, "bad.yaml", "go");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.error().describe().find("bad.yaml"), std::string::npos) << r.error().describe();
  }
}

TEST(ScenarioYamlLoop, EveryDocumentOfAStreamWithMarkersStillParses) {
  const std::string doc = "start:\n  - name: person\n    className: agent\n    attributes: {x: 10, y: 10}\nactions: []\n";
  auto r = parse_scenarios_yaml(doc + "---\n" + doc + "...\n---\n" + doc + "---\n", "ok.yaml", "go");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->size(), 3u);
}

}  // namespace
}  // namespace verbd::sim
