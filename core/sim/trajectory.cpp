#include "core/sim/trajectory.h"

namespace verbd::sim {

Tracks Trajectory::tracks() const {
  Tracks t;
  t.objects = objects;
  t.frames.reserve(steps.size());
  for (const auto& step : steps) t.frames.push_back(step.objects);
  return t;
}

Pmts Trajectory::states() const {
  Pmts out;
  out.reserve(steps.size());
  for (const TrajectoryStep& s : steps) out.push_back(s.state);
  return out;
}

std::vector<Action> Trajectory::actions() const {
  std::vector<Action> out;
  for (std::size_t i = 1; i < steps.size(); ++i) out.push_back(steps[i].action);
  return out;
}

Trajectory run_episode(const Scene& scene, const RelationExtractor& extractor, const Policy& policy,
                       std::size_t max_actions, const WorldSnapshot* start) {
  Trajectory t;
  t.objects = scene.objects;
  TrajectoryStep first;
  first.snapshot = start != nullptr ? *start : initial_snapshot(scene);
  first.objects = object_states(first.snapshot);
  first.state = extractor.extract(first.objects, nullptr, nullptr);
  t.steps.push_back(std::move(first));
  while (t.steps.size() <= max_actions) {
    const std::optional<Action> action = policy(scene, t);
    if (!action) break;
    Transition tr = advance(scene, t.steps.back().snapshot, *action);
    TrajectoryStep step;
    step.action = *action;
    step.objects = object_states(tr.next);
    step.state = extractor.extract(step.objects, &t.steps.back().objects, &tr.outcome.collided);
    step.snapshot = std::move(tr.next);
    t.steps.push_back(std::move(step));
  }
  return t;
}

Trajectory replay(const Scene& scene, const RelationExtractor& extractor, const std::vector<Action>& actions,
                  const WorldSnapshot* start) {
  const Policy play = [&actions](const Scene&, const Trajectory& so_far) -> std::optional<Action> {
    const std::size_t k = so_far.steps.size() - 1;
    if (k >= actions.size()) return std::nullopt;
    return actions[k];
  };
  return run_episode(scene, extractor, play, actions.size(), start);
}

nlohmann::json trajectory_to_json(const Trajectory& t, const SymbolTable& symbols) {
  nlohmann::json objects = nlohmann::json::array();
  for (const TrackObject& o : t.objects) {
    objects.push_back({{"name", o.name}, {"className", class_name(o.cls)}, {"radius", o.radius}});
  }
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t k = 0; k < t.steps.size(); ++k) {
    const TrajectoryStep& s = t.steps[k];
    nlohmann::json objs = nlohmann::json::array();
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
      const ObjectState& o = s.objects[i];
      objs.push_back({{"name", t.objects[i].name}, {"x", o.x}, {"y", o.y}, {"heading", o.heading},
                      {"vx", o.vx}, {"vy", o.vy}, {"omega", o.omega}});
    }
    nlohmann::json state = nlohmann::json::array();
    for (PropId p : s.state.props()) state.push_back(symbols.name(p));
    steps.push_back({{"step", k}, {"action", s.action.str()}, {"objects", objs}, {"state", state}});
  }
  return {{"objects", objects}, {"steps", steps}};
}

}  // namespace verbd::sim
