#include "api/views.h"

namespace verbd::api {

using nlohmann::json;

json verb_json(const storage::Verb& v) {
  return {{"name", v.name},
          {"roles", v.roles},
          {"created_at", v.created_at},
          {"demonstrations", v.demonstrations},
          {"labels",
           {{"success", v.labels.success},
            {"violation", v.labels.violation},
            {"neither", v.labels.neither},
            {"unlabelled", v.labels.unlabelled}}}};
}

json demo_json(const storage::Demonstration& d) {
  json j{{"id", d.id},
         {"verb", d.verb},
         {"source", storage::source_name(d.source)},
         {"label", d.label ? json(label_name(*d.label)) : json(nullptr)},
         {"binding", binding_json(d.binding)},
         {"trace_format", d.trace_format},
         {"steps", d.steps},
         {"fluents", d.fluents},
         {"scenario", d.scenario ? json(*d.scenario) : json(nullptr)},
         {"created_at", d.created_at},
         {"updated_at", d.updated_at}};
  if (d.trace_json) j["trace"] = json::parse(*d.trace_json, nullptr, false);
  return j;
}

json scenario_set_json(const storage::ScenarioSet& s) {
  return {{"id", s.id},
          {"name", s.name},
          {"scenarios", s.count},
          {"count", s.count},
          {"created_at", s.created_at},
          {"url", "/v1/scenarios/" + std::to_string(s.id)}};
}

json created_scenario_set_json(const storage::ScenarioSet& s) {
  json out = scenario_set_json(s);
  json verbs = json::array();
  const json list = json::parse(s.scenarios_json.value_or("[]"), nullptr, false);
  if (list.is_array()) {
    for (const auto& sc : list) {
      const bool named = sc.contains("verb") && sc["verb"].is_string() && !sc["verb"].get<std::string>().empty();
      verbs.push_back(named ? sc["verb"] : json(nullptr));
    }
  }
  out["verbs"] = std::move(verbs);
  out["warnings"] = json::array();
  return out;
}

}  // namespace verbd::api
