#include "core/teach/demonstrations.h"

#include <filesystem>

#include "core/sim/generator.h"
#include "core/sim/scenario_yaml.h"
#include "core/sim/teacher.h"
#include "core/sim/validators.h"
#include "core/sim/world.h"

namespace verbd {

Result<DemonstrationSet> teacher_demonstrations(const std::string& source,
                                                const std::vector<std::string>& verbs,
                                                SymbolTable& symbols, std::size_t per_verb,
                                                std::uint64_t seed, sim::ScenarioFamily family) {
  sim::init_physics();
  DemonstrationSet out;
  for (const auto& verb : verbs) {
    std::vector<sim::Scenario> scenarios;
    std::error_code ec;
    if (std::filesystem::is_regular_file(source, ec)) {
      auto loaded = sim::load_scenarios(source);  // one teacher file: every verb's list from it
      if (!loaded) return loaded.error();
      scenarios = std::move(loaded).value();
    } else if (source == "generated") {
      auto g = sim::generate_scenarios(verb, per_verb, seed, family);
      if (!g) return g.error();
      scenarios = std::move(g).value();
    } else {
      const std::string path = (std::filesystem::path(source) / (verb + ".yaml")).string();
      auto loaded = sim::load_scenarios(path);
      if (!loaded) return loaded.error();
      scenarios = std::move(loaded).value();
    }
    auto& list = out.by_verb[verb];
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      sim::Scenario& sc = scenarios[i];
      if (sc.verb.empty()) sc.verb = verb;
      const std::string where = sc.source.empty() ? verb + "#" + std::to_string(i) : sc.source;
      auto scene = sim::make_scene(sc);
      auto binding = sim::bind_roles(sc, verb);
      if (!scene || !binding) {
        out.skipped.push_back(where + ": " + (scene ? "roles cannot be bound" : scene.error().describe()));
        continue;
      }
      const sim::RelationExtractor extractor(scene->objects, symbols);
      auto demo = sim::demonstrate(*scene, verb, *binding, extractor);
      if (!demo) {
        out.skipped.push_back(where + ": " + demo.error().describe());
        continue;
      }
      Pmts trace = demo->states();
      auto verdict = sim::validate(verb, trace, symbols, *binding);
      if (!verdict || verdict->label != Label::kSuccess) {
        out.skipped.push_back(where + ": the teacher's demonstration is not a success (" +
                              (verdict ? label_name(verdict->label) : verdict.error().describe()) + ")");
        continue;
      }
      list.push_back({verb, sc, std::move(trace)});
    }
  }
  return out;
}

}  // namespace verbd
