// Reading and writing the teacher's scenario files (YAML, yaml-cpp):
// `---`-separated documents, each with `start` (a list of objects: name,
// className, attributes {x, y in units of 0.2 m, heading in units of π/4,
// vx, vy in 0.2 m/s, vtheta in π/4 rad/s, radius in metres}) and `actions`
// (a list of "agent FLRB" items such as "person 1000"), optionally `verb`.
//
// Errors name the file, the document index (0-based, as `verbd simulate
// --index` counts) and the field, e.g.
// "go.yaml: document 3: start[1].attributes.x: expected a number, got 'abc'";
// text that is not UTF-8 is refused naming its line and column
// ("go.yaml:4:12: invalid UTF-8 (byte 0xFF)").
// An item holding several actions ("person 1000 person 1000", a missing
// comma in the original avoid file) is read as those actions and reported
// in Scenario::warnings. Pure functions; thread-safe.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/qual/result.h"
#include "core/sim/scenario.h"

namespace verbd::sim {

// Parses YAML text. `source` names it in errors (usually the file name);
// `default_verb` is used for documents without a `verb` key.
Result<std::vector<Scenario>> parse_scenarios_yaml(std::string_view text, const std::string& source,
                                                   const std::string& default_verb);

// Reads a file; the default verb is the file's stem ("go_via.yaml" →
// "go_via") when it names a known verb.
Result<std::vector<Scenario>> load_scenarios(const std::string& path);

// Writes scenarios in the teacher format (with a `verb` key), so that
// parse_scenarios_yaml gives them back.
std::string scenarios_to_yaml(const std::vector<Scenario>& scenarios);

}  // namespace verbd::sim
