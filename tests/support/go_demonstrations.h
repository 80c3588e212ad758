// The scripted teacher's demonstrations of generated scenarios, lifted to
// the roles as learning lifts them: the training sets of the planner tests
// and benchmarks (go on 8 scenarios of the teacher family, seed 5, and the
// hard family's for the verbs that need it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/recognize/recognizer.h"
#include "core/teach/demonstrations.h"

namespace verbd::testing {

// The teacher's demonstrations of `verb` on `count` generated scenarios of
// `family` (seed `seed`), lifted.
inline std::vector<Pmts> lifted_teacher_demonstrations(
    SymbolTable& symbols, const std::string& verb, std::size_t count, std::uint64_t seed,
    sim::ScenarioFamily family = sim::ScenarioFamily::kTeacher) {
  auto demos = teacher_demonstrations("generated", {verb}, symbols, count, seed, family).value();
  std::vector<Pmts> lifted;
  for (const auto& d : demos.by_verb.at(verb)) {
    lifted.push_back(lift_trace(d.trace, *sim::bind_roles(d.scenario, verb), symbols));
  }
  return lifted;
}

inline std::vector<Pmts> lifted_go_demonstrations(SymbolTable& symbols) {
  return lifted_teacher_demonstrations(symbols, "go", 8, 5);
}

}  // namespace verbd::testing
