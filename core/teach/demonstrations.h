// Teacher demonstrations as the experiments use them: for each scenario of
// each verb, the scripted teacher's trajectory (sim/teacher.h) as a grounded
// relational trace, with the scenario it came from. Read from a folder of
// teacher files (one <verb>.yaml per verb) or generated (sim/generator.h).
//
// Pure functions of their inputs (deterministic); they intern into the given
// SymbolTable, so call them from one thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/qual/result.h"
#include "core/qual/state.h"
#include "core/sim/generator.h"
#include "core/sim/scenario.h"

namespace verbd {

struct Demonstration {
  std::string verb;         // the verb the teacher demonstrated
  sim::Scenario scenario;   // where
  Pmts trace;               // grounded relational states, step 0 first
};

// The verbs the experiments use, in order.
inline const std::vector<std::string> kExperimentVerbs = {"go", "go_via", "follow", "intercept",
                                                          "avoid", "meet"};

// Demonstrations of every verb of `verbs`: from `<dir>/<verb>.yaml` when
// `source` is a folder, from the file's scenarios when it is a teacher file
// (usually with one verb), or `per_verb` generated scenarios per verb
// (seeded, of `family`) when `source` is "generated". Scenarios where the teacher's trajectory is
// not a success by the verb's validator are skipped and listed in `skipped`
// ("go.yaml#3: …").
struct DemonstrationSet {
  std::map<std::string, std::vector<Demonstration>> by_verb;
  std::vector<std::string> skipped;
};
Result<DemonstrationSet> teacher_demonstrations(const std::string& source,
                                                const std::vector<std::string>& verbs,
                                                SymbolTable& symbols, std::size_t per_verb = 30,
                                                std::uint64_t seed = 1,
                                                sim::ScenarioFamily family = sim::ScenarioFamily::kTeacher);

}  // namespace verbd
