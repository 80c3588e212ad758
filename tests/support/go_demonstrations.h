// The scripted teacher's demonstrations of go on 8 generated scenarios
// (seed 5), lifted to the roles as learning lifts them: the training set of
// the planner tests and benchmarks.
#pragma once

#include <vector>

#include "core/recognize/recognizer.h"
#include "core/teach/demonstrations.h"

namespace verbd::testing {

inline std::vector<Pmts> lifted_go_demonstrations(SymbolTable& symbols) {
  auto demos = teacher_demonstrations("generated", {"go"}, symbols, 8, 5).value();
  std::vector<Pmts> lifted;
  for (const auto& d : demos.by_verb.at("go")) {
    lifted.push_back(lift_trace(d.trace, *sim::bind_roles(d.scenario, "go"), symbols));
  }
  return lifted;
}

}  // namespace verbd::testing
