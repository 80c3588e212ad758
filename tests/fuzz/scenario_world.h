// For the scenario harnesses: a scenario that parses is also made into a
// scene and a world that takes one action, as an execution of it would. A
// number the reader lets through but the simulator cannot hold (Box2D aborts
// the process on an angle or velocity that is not a finite float) is found
// here, not in the daemon's job thread.
#pragma once

#include "core/sim/scenario.h"
#include "core/sim/world.h"

namespace verbd::fuzz {

inline void run_one_action(const sim::Scenario& scenario) {
  const auto scene = sim::make_scene(scenario);
  if (!scene) return;
  (void)sim::advance(*scene, sim::initial_snapshot(*scene), sim::Action{});
}

}  // namespace verbd::fuzz
