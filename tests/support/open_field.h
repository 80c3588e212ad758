// A go scenario without obstacles, for planner and daemon tests: the person
// at (10, 10) facing +x, the place (dx, dy) away.
#pragma once

#include "core/sim/scenario.h"

namespace verbd::testing {

inline sim::Scenario open_field(double dx = 2, double dy = 0) {
  sim::Scenario s;
  s.verb = "go";
  sim::ObjectSpec person{"person", sim::ObjectClass::kAgent, {}, 0.25};
  person.start.x = 10;
  person.start.y = 10;
  sim::ObjectSpec place{"place", sim::ObjectClass::kObstacle, {}, 0.5};
  place.start.x = 10 + dx;
  place.start.y = 10 + dy;
  s.objects = {person, place};
  return s;
}

}  // namespace verbd::testing
