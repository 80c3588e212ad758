#include "core/sim/horizon.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "core/sim/teacher.h"
#include "core/sim/validators.h"
#include "core/sim/world.h"

namespace verbd::sim {

namespace {

std::int32_t clamp_horizon(double actions) {
  return static_cast<std::int32_t>(
      std::clamp(std::ceil(actions), static_cast<double>(kMinHorizon), static_cast<double>(kMaxHorizon)));
}

// Actions of R from rest until the agent has turned half a circle, on the
// contact-free model.
int half_turn_actions() {
  static const int n = [] {
    ObjectState s{};
    const Action right{Action::kRight};
    int k = 0;
    double turned = 0;
    while (turned < std::numbers::pi && k < 100) {
      const double before = s.heading;
      s = predict_free_motion(s, kAgentRadius, right);
      turned += std::abs(normalize_angle(s.heading - before));
      ++k;
    }
    return k;
  }();
  return n;
}

// The teacher's actions when its demonstration is a success, else nullopt.
std::optional<std::size_t> teacher_actions(const Scene& scene, const std::string& verb, const RoleBinding& binding) {
  if (find_verb(verb) == nullptr) return std::nullopt;
  if (!TeacherPolicy::make(scene, verb, binding)) return std::nullopt;
  SymbolTable symbols;
  const RelationExtractor extractor(scene.objects, symbols);
  auto t = demonstrate(scene, verb, binding, extractor);
  if (!t) return std::nullopt;
  auto verdict = validate(verb, t->states(), symbols, binding);
  if (!verdict || verdict->label != Label::kSuccess) return std::nullopt;
  return t->actions().size();
}

}  // namespace

std::string_view horizon_rule_name(HorizonRule rule) {
  return rule == HorizonRule::kTeacher ? "teacher" : "geometric";
}

Result<Horizon> scene_horizon(const Scenario& scenario, const std::string& verb, const RoleBinding& binding) {
  init_physics();
  auto scene = make_scene(scenario);
  if (!scene) return scene.error();
  auto index = [&](const std::string& role) -> Result<std::optional<std::size_t>> {
    for (const auto& [r, object] : binding) {
      if (r != role) continue;
      for (std::size_t i = 0; i < scene->objects.size(); ++i) {
        if (scene->objects[i].name == object) return std::optional<std::size_t>(i);
      }
      return Error{"the binding names '" + object + "', which the scenario lacks", "binding." + role};
    }
    return std::optional<std::size_t>();
  };
  for (const auto& [role, object] : binding) {
    if (auto i = index(role); !i) return i.error();
  }
  Horizon h;
  if (const auto n = teacher_actions(*scene, verb, binding)) {
    h.rule = HorizonRule::kTeacher;
    h.teacher_actions = static_cast<std::int32_t>(*n);
    h.max_actions = clamp_horizon(2.0 * static_cast<double>(*n));
    return h;
  }
  const auto at = [&](std::size_t i) { return scene->start[i]; };
  const std::optional<std::size_t> bound_agent = *index("agent");
  const std::size_t agent_index = bound_agent ? *bound_agent : scene->actor;
  const ObjectState agent = at(agent_index);
  const auto distance = [](const ObjectState& a, const ObjectState& b) { return std::hypot(a.x - b.x, a.y - b.y); };
  const std::optional<std::size_t> place = *index("place"), waypoint = *index("waypoint");
  double way = 0;
  if (place) {
    way = waypoint ? distance(agent, at(*waypoint)) + distance(at(*waypoint), at(*place)) : distance(agent, at(*place));
  } else {
    for (const auto& [role, object] : binding) {
      const std::size_t i = **index(role);
      if (i != agent_index) way = std::max(way, distance(agent, at(i)));
    }
  }
  h.rule = HorizonRule::kGeometric;
  h.way_metres = way;
  h.max_actions = clamp_horizon(2.0 * (std::ceil(way / kCruiseStep) + half_turn_actions()));
  return h;
}

}  // namespace verbd::sim
