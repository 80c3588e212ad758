#include "core/sim/teacher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace verbd::sim {

namespace {

constexpr double kPi = std::numbers::pi;

struct Vec {
  double x = 0, y = 0;
  Vec operator+(Vec o) const { return {x + o.x, y + o.y}; }
  Vec operator-(Vec o) const { return {x - o.x, y - o.y}; }
  Vec operator*(double k) const { return {x * k, y * k}; }
  double dot(Vec o) const { return x * o.x + y * o.y; }
  double norm() const { return std::hypot(x, y); }
  Vec unit() const {
    const double n = norm();
    return n > 1e-9 ? Vec{x / n, y / n} : Vec{1, 0};
  }
};

Vec pos(const ObjectState& s) { return {s.x, s.y}; }
Vec vel(const ObjectState& s) { return {s.vx, s.vy}; }

// The agent's kinematic state, advanced one action at a time on the
// contact-free model of world.h (predict_free_motion).
struct Kinematics {
  Vec p, v;
  double heading, omega;
};
Kinematics predict(const Kinematics& k, double radius, Action a) {
  const ObjectState next =
      predict_free_motion(ObjectState{k.p.x, k.p.y, k.heading, k.v.x, k.v.y, k.omega}, radius, a);
  return {pos(next), vel(next), next.heading, next.omega};
}

enum class Mode { kStop, kPass };

// The velocity wanted at p: towards the target; when stopping, slowing in
// proportion to the distance and zero within 0.12 m (a push changes the
// speed by 0.7 m/s: finer is not possible).
Vec wanted_velocity(Vec p, Vec target, Mode mode, double pass_speed) {
  const Vec to = target - p;
  const double d = to.norm();
  if (mode == Mode::kPass) return to.unit() * pass_speed;
  if (d < 0.12) return {};
  return to.unit() * std::min(2.5, 1.2 * (d - 0.06));
}

// A moving circle to keep clear of: at time t its centre is p + v·t.
struct Hazard {
  Vec p, v;
  double clear;  // wanted centre distance
};

double steer_cost(const Kinematics& k, double t, Vec target, Mode mode, double pass_speed,
                  const std::vector<Hazard>& hazards) {
  const Vec err = k.v - wanted_velocity(k.p, target, mode, pass_speed);
  double cost = err.dot(err);
  const Vec to = target - k.p;
  if (to.norm() > 0.15) {  // prefer facing the target
    const double e = normalize_angle(std::atan2(to.y, to.x) - k.heading);
    cost += 0.3 * e * e;
  }
  // Stopping: also the remaining distance, so that a push and a brake that
  // creep the last few decimetres beat waiting (the velocity field alone
  // wants less than one push can give there).
  if (mode == Mode::kStop) cost += 0.5 * to.dot(to);
  for (const Hazard& h : hazards) {
    const double d = (k.p - (h.p + h.v * t)).norm();
    if (d < h.clear) cost += 50.0 * (h.clear - d) * (h.clear - d);
  }
  return cost;
}

// One action steering `me` towards `target` — stopping there, or passing
// through at `pass_speed` — while keeping clear of `hazards`. Two actions
// are searched (81 sequences) on the contact-free model of the agent, so
// that it can turn first to brake or push next; the cost after each action
// is the distance of the predicted velocity from the wanted one, a
// preference for facing the target, and a steep penalty inside a hazard's
// clearance.
Action steer(const ObjectState& me, double radius, Vec target, Mode mode, double pass_speed = 3.5,
             const std::vector<Hazard>& hazards = {}) {
  const Kinematics k0{pos(me), vel(me), me.heading, me.omega};
  const double dt = Physics::kTimeStep * Physics::kStepsPerAction;
  Action best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Action a : all_actions()) {
    const Kinematics k1 = predict(k0, radius, a);
    const double c1 = steer_cost(k1, dt, target, mode, pass_speed, hazards);
    double c2 = std::numeric_limits<double>::infinity();
    for (const Action b : all_actions()) {
      c2 = std::min(c2, steer_cost(predict(k1, radius, b), 2 * dt, target, mode, pass_speed, hazards));
    }
    const double cost = c1 + c2;
    if (cost < best_cost - 1e-12) {
      best_cost = cost;
      best = a;
    }
  }
  return best;
}

double segment_distance(Vec p, Vec a, Vec b) {
  const Vec ab = b - a;
  const double len2 = ab.dot(ab);
  const double t = len2 == 0 ? 0 : std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + ab * t)).norm();
}

struct Segment {
  Vec a, b;  // a point when a == b
};

// A point inside the place, `rho` from its centre, at least `clear` from the
// segments (where other objects are or are heading), closest to `from`; the
// clearest point when none is clear enough.
Vec free_spot(Vec centre, double rho, const std::vector<Segment>& keep_off, Vec from, double clear) {
  Vec best = centre, fallback = centre;
  double best_d = std::numeric_limits<double>::infinity(), fallback_clear = -1;
  for (int k = 0; k < 16; ++k) {
    const double ang = k * kPi / 8;
    const Vec c = centre + Vec{std::cos(ang), std::sin(ang)} * rho;
    double m = std::numeric_limits<double>::infinity();
    for (const Segment& s : keep_off) m = std::min(m, segment_distance(c, s.a, s.b));
    if (m >= clear && (c - from).norm() < best_d) {
      best_d = (c - from).norm();
      best = c;
    }
    if (m > fallback_clear) {
      fallback_clear = m;
      fallback = c;
    }
  }
  return best_d < std::numeric_limits<double>::infinity() ? best : fallback;
}

bool touched_ever(const Trajectory& t, std::size_t a, std::size_t b) {
  for (const TrajectoryStep& s : t.steps) {
    if (circles_touch(s.objects[a], t.objects[a].radius, s.objects[b], t.objects[b].radius)) return true;
  }
  return false;
}

}  // namespace

Result<TeacherPolicy> TeacherPolicy::make(const Scene& scene, const std::string& verb, const RoleBinding& binding) {
  const VerbInfo* info = find_verb(verb);
  if (info == nullptr) return Error{"unknown verb '" + verb + "'", "verb"};
  TeacherPolicy p;
  p.verb_ = verb;
  auto index = [&scene](const std::string& name) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      if (scene.objects[i].name == name) return i;
    }
    return std::nullopt;
  };
  for (const std::string& role : info->roles) {
    std::optional<std::size_t> idx;
    for (const auto& [r, object] : binding) {
      if (r == role) idx = index(object);
    }
    if (!idx) return Error{"the binding names no object of the scene for role '" + role + "'", "binding"};
    if (role == "agent") {
      p.agent_ = *idx;
    } else if (role == "place") {
      p.place_ = *idx;
    } else if (role == "waypoint") {
      p.waypoint_ = idx;
    } else {
      p.other_ = idx;
    }
  }
  if (p.agent_ != scene.actor) return Error{"the teacher can only drive the scene's controlled agent", "binding"};
  return p;
}

std::optional<Action> TeacherPolicy::operator()(const Scene& scene, const Trajectory& so_far) const {
  const std::vector<ObjectState>& objs = so_far.steps.back().objects;
  const ObjectState& me = objs[agent_];
  const double radius = scene.objects[agent_].radius;
  const Vec place = pos(objs[place_]);
  // Facts read from the step states (the Collision propositions also see
  // contacts between steps; geometry here is the conservative stand-in).
  auto touching_now = [&](std::size_t a, std::size_t b) {
    return circles_touch(objs[a], scene.objects[a].radius, objs[b], scene.objects[b].radius);
  };
  const bool at_place = touching_now(agent_, place_);
  const bool resting = vel(me).norm() < 0.15 && (pos(me) - place).norm() < 0.6;

  if (verb_ == "intercept") {
    if (touched_ever(so_far, agent_, *other_)) return std::nullopt;
    const ObjectState& e = objs[*other_];
    const double d = (pos(e) - pos(me)).norm();
    const Vec aim = pos(e) + vel(e) * std::clamp(d / 3.0, 0.0, 1.0);
    return steer(me, radius, aim, Mode::kPass);
  }
  if (verb_ == "avoid") {
    if (at_place || touched_ever(so_far, agent_, *other_)) return std::nullopt;
    const ObjectState& e = objs[*other_];
    const Vec enemy = pos(e) + vel(e) * 0.3;
    // The enemy heads for the place at about 1 m/s (it thrusts every 4th
    // action) until it is there: expect it on that line, not where it is.
    const bool enemy_there = touching_now(*other_, place_);
    const Vec enemy_velocity =
        enemy_there ? vel(e) : (place - pos(e)).unit() * std::max(vel(e).norm(), 0.8);
    const std::vector<Hazard> hazards = {{pos(e), enemy_velocity, 1.0}};
    const Vec goal = free_spot(place, 0.55, {{enemy, enemy}}, pos(me), 0.9);
    const bool ahead = (enemy - pos(me)).dot(goal - pos(me)) > 0;  // an enemy behind is no obstacle
    if (ahead && segment_distance(enemy, pos(me), goal) < 1.0 &&
        (enemy - pos(me)).norm() < (goal - pos(me)).norm()) {
      // Detour: a point beside the enemy, on the agent's side of the line to the goal.
      const Vec dir = (goal - pos(me)).unit();
      Vec side{-dir.y, dir.x};
      if (side.dot(pos(me) - enemy) < 0) side = side * -1.0;
      return steer(me, radius, enemy + side * 1.1, Mode::kPass, 3.5, hazards);
    }
    return steer(me, radius, goal, Mode::kPass, 3.5, hazards);
  }
  if (verb_ == "go") {
    if (at_place && resting) return std::nullopt;
    return steer(me, radius, place, Mode::kStop);
  }
  if (verb_ == "go_via") {
    if (!touched_ever(so_far, agent_, *waypoint_)) {
      return steer(me, radius, pos(objs[*waypoint_]), Mode::kPass, 2.0);
    }
    if (at_place && resting) return std::nullopt;
    return steer(me, radius, place, Mode::kStop);
  }
  const ObjectState& other = objs[*other_];
  // Keep off the other agent and its way to the centre of the place.
  const Vec spot = free_spot(place, 0.4, {{pos(other), place}}, pos(me), 0.5);
  if (verb_ == "follow" && !touched_ever(so_far, *other_, place_)) {
    // Trail the leader, staying out of the place until it has arrived.
    Vec trail = pos(other) + (pos(me) - pos(other)).unit() * 1.2;
    if ((trail - place).norm() < 1.4) trail = place + (trail - place).unit() * 1.4;
    return steer(me, radius, trail, Mode::kStop);
  }
  const bool other_done = touching_now(*other_, place_);
  if (at_place && resting && (verb_ == "follow" || other_done)) return std::nullopt;
  // Do not barge into the other agent while it is still coming in (once it
  // is there, the spot is already clear of it and a hazard would only
  // block the way in).
  if (other_done) return steer(me, radius, spot, Mode::kStop);
  return steer(me, radius, spot, Mode::kStop, 0, {{pos(other), vel(other), 0.55}});
}

Result<Trajectory> demonstrate(const Scene& scene, const std::string& verb, const RoleBinding& binding,
                               const RelationExtractor& extractor, std::size_t max_actions) {
  auto policy = TeacherPolicy::make(scene, verb, binding);
  if (!policy) return policy.error();
  const TeacherPolicy teacher = *policy;
  return run_episode(
      scene, extractor, [&teacher](const Scene& s, const Trajectory& t) { return teacher(s, t); }, max_actions);
}

}  // namespace verbd::sim
