// The scripted teacher's demonstration of a verb on a scenario, as the
// "states" trace a client would post (one array of true propositions per
// step), bound from the scenario's layout.
#pragma once

#include <nlohmann/json.hpp>

#include "core/sim/scenario.h"
#include "core/sim/teacher.h"
#include "core/sim/world.h"

namespace verbd::testing {

inline nlohmann::json teacher_states(const sim::Scenario& sc, const std::string& verb = "go") {
  sim::init_physics();
  SymbolTable symbols;
  const sim::Scene scene = sim::make_scene(sc).value();
  const sim::RelationExtractor extractor(scene.objects, symbols);
  const auto t = sim::demonstrate(scene, verb, sim::bind_roles(sc, verb).value(), extractor).value();
  nlohmann::json states = nlohmann::json::array();
  for (const auto& st : t.states()) {
    nlohmann::json s = nlohmann::json::array();
    for (PropId p : st.props()) s.push_back(symbols.name(p));
    states.push_back(std::move(s));
  }
  return states;
}

}  // namespace verbd::testing
