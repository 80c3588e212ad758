#include "core/sim/scenario.h"

#include <cmath>
#include <cstdio>
#include <set>

namespace verbd::sim {

std::optional<std::size_t> Scenario::find(const std::string& name) const {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].name == name) return i;
  }
  return std::nullopt;
}

Status validate_scenario(const Scenario& s) {
  std::set<std::string> names;
  if (s.objects.empty()) return Error{"a scenario needs at least one object", "objects"};
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectSpec& o = s.objects[i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    if (o.name.empty()) return Error{"object name is empty", where + ".name"};
    if (o.name.find_first_of(" ,()") != std::string::npos) {
      return Error{"object name '" + o.name + "' may not contain spaces, commas or parentheses", where + ".name"};
    }
    if (!names.insert(o.name).second) return Error{"duplicate object name '" + o.name + "'", where + ".name"};
    const std::pair<const char*, double> fields[] = {{"x", o.start.x},   {"y", o.start.y},
                                                     {"heading", o.start.heading}, {"vx", o.start.vx},
                                                     {"vy", o.start.vy}, {"omega", o.start.omega}};
    for (const auto& [field, value] : fields) {
      if (!std::isfinite(value)) return Error{"must be a finite number", where + "." + field};
    }
    // Bounded too, on every path into a world: Box2D aborts the process on
    // an angle or velocity that is not a finite float (scenario.h).
    struct Bound {
      const char* field;
      double value, limit;
      const char* unit;
    };
    const Bound bounded[] = {{"heading", o.start.heading, kMaxHeading, "rad"},
                             {"vx", o.start.vx, kMaxSpeed, "m/s"},
                             {"vy", o.start.vy, kMaxSpeed, "m/s"},
                             {"omega", o.start.omega, kMaxTurnRate, "rad/s"}};
    for (const Bound& b : bounded) {
      if (std::fabs(b.value) > b.limit) {
        char message[160];
        std::snprintf(message, sizeof message, "must be between -%g and %g %s, got %g", b.limit, b.limit,
                      b.unit, b.value);
        return Error{message, where + "." + b.field};
      }
    }
    if (!(o.radius >= 0.05 && o.radius <= 5.0)) {
      return Error{"radius must be between 0.05 and 5 m, got " + std::to_string(o.radius), where + ".radius"};
    }
    if (o.start.x - o.radius < 0 || o.start.x + o.radius > kRoomSize) {
      return Error{"object lies outside the 25 m room (x = " + std::to_string(o.start.x) + " m)", where + ".x"};
    }
    if (o.start.y - o.radius < 0 || o.start.y + o.radius > kRoomSize) {
      return Error{"object lies outside the 25 m room (y = " + std::to_string(o.start.y) + " m)", where + ".y"};
    }
  }
  for (std::size_t i = 0; i < s.actions.size(); ++i) {
    const std::string where = "actions[" + std::to_string(i) + "]";
    const auto idx = s.find(s.actions[i].agent);
    if (!idx) return Error{"no object named '" + s.actions[i].agent + "'", where + ".agent"};
    if (s.objects[*idx].cls != ObjectClass::kAgent) {
      return Error{"'" + s.actions[i].agent + "' is an obstacle, only agents act", where + ".agent"};
    }
    if (s.actions[i].agent != s.actions[0].agent) {
      return Error{"every action must be for the same agent ('" + s.actions[0].agent + "')", where + ".agent"};
    }
    if (!s.actions[i].action.valid()) return Error{"invalid action bits", where + ".action"};
  }
  return Status::Ok();
}

const std::vector<VerbInfo>& verbs() {
  static const std::vector<VerbInfo> table = {
      {"go", {"agent", "place"}},
      {"go_via", {"agent", "waypoint", "place"}},
      {"follow", {"agent", "leader", "place"}},
      {"intercept", {"agent", "enemy", "place"}},
      {"avoid", {"agent", "enemy", "place"}},
      {"meet", {"agent", "other", "place"}},
  };
  return table;
}

const VerbInfo* find_verb(const std::string& name) {
  for (const VerbInfo& v : verbs()) {
    if (name == v.name) return &v;
  }
  return nullptr;
}

std::optional<std::size_t> controlled_agent(const Scenario& s) {
  if (!s.actions.empty()) {
    const auto idx = s.find(s.actions[0].agent);
    if (idx && s.objects[*idx].cls == ObjectClass::kAgent) return idx;
  }
  const auto person = s.find("person");
  if (person && s.objects[*person].cls == ObjectClass::kAgent) return person;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    if (s.objects[i].cls == ObjectClass::kAgent) return i;
  }
  return std::nullopt;
}

namespace {

std::optional<std::size_t> find_place(const Scenario& s) {
  const auto place = s.find("place");
  if (place && s.objects[*place].cls == ObjectClass::kObstacle) return place;
  std::optional<std::size_t> only;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    if (s.objects[i].cls != ObjectClass::kObstacle || s.objects[i].name == "waypoint") continue;
    if (only) return std::nullopt;  // ambiguous
    only = i;
  }
  return only;
}

}  // namespace

std::optional<RoleBinding> bind_roles(const Scenario& s, const std::string& verb) {
  const VerbInfo* info = find_verb(verb);
  const auto agent = controlled_agent(s);
  if (info == nullptr || !agent) return std::nullopt;
  RoleBinding binding;
  for (const std::string& role : info->roles) {
    std::optional<std::size_t> idx;
    if (role == "agent") {
      idx = agent;
    } else if (role == "place") {
      idx = find_place(s);
    } else if (role == "waypoint") {
      idx = s.find("waypoint");
      if (idx && s.objects[*idx].cls != ObjectClass::kObstacle) idx.reset();
    } else {  // leader, enemy, other: the first agent that is not the controlled one
      for (std::size_t i = 0; i < s.objects.size() && !idx; ++i) {
        if (i != *agent && s.objects[i].cls == ObjectClass::kAgent) idx = i;
      }
    }
    if (!idx) return std::nullopt;
    binding.emplace_back(role, s.objects[*idx].name);
  }
  return binding;
}

nlohmann::json scenario_to_json(const Scenario& s) {
  nlohmann::json objects = nlohmann::json::array();
  for (const ObjectSpec& o : s.objects) {
    objects.push_back({{"name", o.name},
                       {"className", class_name(o.cls)},
                       {"x", o.start.x},
                       {"y", o.start.y},
                       {"heading", o.start.heading},
                       {"vx", o.start.vx},
                       {"vy", o.start.vy},
                       {"omega", o.start.omega},
                       {"radius", o.radius}});
  }
  nlohmann::json actions = nlohmann::json::array();
  for (const ScriptedAction& a : s.actions) actions.push_back(a.agent + " " + a.action.str());
  return {{"verb", s.verb}, {"source", s.source}, {"objects", objects}, {"actions", actions}};
}

Result<Scenario> scenario_from_json(const nlohmann::json& j) {
  if (!j.is_object()) return Error{"a scenario must be a JSON object", ""};
  Scenario s;
  if (j.contains("verb")) {
    if (!j["verb"].is_string()) return Error{"must be a string", "verb"};
    s.verb = j["verb"].get<std::string>();
    if (!s.verb.empty() && find_verb(s.verb) == nullptr) return Error{"unknown verb '" + s.verb + "'", "verb"};
  }
  if (j.contains("source") && j["source"].is_string()) s.source = j["source"].get<std::string>();
  if (!j.contains("objects") || !j["objects"].is_array()) return Error{"required list of objects", "objects"};
  for (std::size_t i = 0; i < j["objects"].size(); ++i) {
    const auto& o = j["objects"][i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    if (!o.is_object()) return Error{"must be an object", where};
    ObjectSpec spec;
    if (!o.contains("name") || !o["name"].is_string()) return Error{"required string", where + ".name"};
    spec.name = o["name"].get<std::string>();
    if (!o.contains("className") || !o["className"].is_string()) {
      return Error{"required string 'agent' or 'obstacle'", where + ".className"};
    }
    auto cls = parse_class(o["className"].get<std::string>());
    if (!cls) return Error{cls.error().message, where + ".className"};
    spec.cls = *cls;
    spec.radius = spec.cls == ObjectClass::kAgent ? kAgentRadius : kObstacleRadius;
    const std::pair<const char*, double*> fields[] = {
        {"x", &spec.start.x},   {"y", &spec.start.y},   {"heading", &spec.start.heading}, {"vx", &spec.start.vx},
        {"vy", &spec.start.vy}, {"omega", &spec.start.omega}, {"radius", &spec.radius}};
    for (const auto& [field, target] : fields) {
      if (!o.contains(field)) {
        if (std::string_view(field) == "x" || std::string_view(field) == "y") {
          return Error{"required number (metres)", where + "." + field};
        }
        continue;
      }
      if (!o[field].is_number()) return Error{"must be a number", where + "." + field};
      *target = o[field].get<double>();
    }
    s.objects.push_back(std::move(spec));
  }
  if (j.contains("actions")) {
    if (!j["actions"].is_array()) return Error{"must be a list of \"agent FLRB\" strings", "actions"};
    for (std::size_t i = 0; i < j["actions"].size(); ++i) {
      const auto& a = j["actions"][i];
      const std::string where = "actions[" + std::to_string(i) + "]";
      if (!a.is_string()) return Error{"must be a string such as \"person 1000\"", where};
      const std::string text = a.get<std::string>();
      const auto space = text.find(' ');
      if (space == std::string::npos) return Error{"expected \"agent FLRB\", got '" + text + "'", where};
      auto action = parse_action(text.substr(space + 1));
      if (!action) return Error{action.error().message, where};
      s.actions.push_back({text.substr(0, space), *action});
    }
  }
  if (Status st = validate_scenario(s); !st) return st.error();
  return s;
}

}  // namespace verbd::sim
