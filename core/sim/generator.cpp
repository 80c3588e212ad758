#include "core/sim/generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/qual/random.h"
#include "core/sim/relations.h"
#include "core/sim/teacher.h"
#include "core/sim/validators.h"
#include "core/sim/world.h"

namespace verbd::sim {

namespace {

constexpr double kGrid = 0.2;                                // metres per position unit
constexpr double kHeadingGrid = std::numbers::pi / 32.0;     // radians per heading step
constexpr double kWallMargin = 3.0;                          // metres from every wall

// A heading on the π/32 grid (64 steps). `next() % 64` is exact: 64
// divides 2^64.
double angle(SplitMixRng& rng) { return static_cast<double>(rng.next() % 64) * kHeadingGrid; }

struct Point {
  double x, y;
};

double snap(double v) { return std::round(v / kGrid) * kGrid; }
Point snap(Point p) { return {snap(p.x), snap(p.y)}; }
double dist(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }
bool inside(Point p, double margin = kWallMargin) {
  return p.x >= margin && p.x <= kRoomSize - margin && p.y >= margin && p.y <= kRoomSize - margin;
}
// Distance from p to the segment ab.
double segment_distance(Point p, Point a, Point b) {
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  const double t = len2 == 0 ? 0 : std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0);
  return dist(p, {a.x + t * dx, a.y + t * dy});
}

// A grid point at a random distance in [lo, hi] and direction from `from`.
Point around(SplitMixRng& rng, Point from, double lo, double hi) {
  const double r = rng.uniform(lo, hi), a = rng.uniform(0, 2 * std::numbers::pi);
  return snap(Point{from.x + r * std::cos(a), from.y + r * std::sin(a)});
}
Point anywhere(SplitMixRng& rng, double margin = kWallMargin) {
  return snap(Point{rng.uniform(margin, kRoomSize - margin), rng.uniform(margin, kRoomSize - margin)});
}

ObjectSpec object(const char* name, ObjectClass cls, Point p, double heading) {
  ObjectSpec o;
  o.name = name;
  o.cls = cls;
  o.start.x = p.x;
  o.start.y = p.y;
  o.start.heading = cls == ObjectClass::kAgent ? heading : 0.0;
  o.radius = cls == ObjectClass::kAgent ? kAgentRadius : kObstacleRadius;
  return o;
}

// Every point inside the margin and every pair at least kMinSeparation apart.
bool separated(std::vector<Point> points, const Point* other, const Point* waypoint, double margin) {
  if (other != nullptr) points.push_back(*other);
  if (waypoint != nullptr) points.push_back(*waypoint);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!inside(points[i], margin)) return false;
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      if (dist(points[i], points[j]) < kMinSeparation) return false;
    }
  }
  return true;
}

// One attempt at a teacher-family layout; false when a constraint fails (the
// caller draws again).
bool layout(const std::string& verb, SplitMixRng& rng, std::vector<ObjectSpec>& out) {
  out.clear();
  const Point place = anywhere(rng);
  Point agent{}, other{}, waypoint{};
  bool has_other = false, has_waypoint = false;
  if (verb == "go") {
    agent = around(rng, place, 1.5, 6.0);
  } else if (verb == "go_via") {
    waypoint = around(rng, place, 1.5, 5.0);
    agent = around(rng, waypoint, 1.5, 5.0);
    has_waypoint = true;
    // The straight way to the waypoint must not touch the place.
    if (segment_distance(place, agent, waypoint) < 1.5) return false;
  } else if (verb == "follow") {
    other = around(rng, place, 1.5, 4.0);
    agent = around(rng, other, 1.5, 3.0);
    has_other = true;
    // The leader is ahead: closer to the place, and not behind the agent's back.
    if (dist(agent, place) < dist(other, place) + 1.0) return false;
    if (segment_distance(place, agent, other) < 1.2) return false;
  } else if (verb == "intercept") {
    other = around(rng, place, 4.0, 7.0);
    agent = around(rng, other, 2.0, 5.0);
    has_other = true;
    if (dist(agent, place) < 2.5) return false;
  } else if (verb == "avoid") {
    other = around(rng, place, 2.0, 5.0);
    agent = around(rng, place, 3.0, 7.0);
    has_other = true;
    if (dist(agent, other) < 1.5) return false;
  } else {  // meet
    other = around(rng, place, 1.5, 5.0);
    agent = around(rng, place, 1.5, 6.0);
    has_other = true;
  }
  if (!separated({agent, place}, has_other ? &other : nullptr, has_waypoint ? &waypoint : nullptr, kWallMargin)) {
    return false;
  }
  out.push_back(object("person", ObjectClass::kAgent, agent, angle(rng)));
  if (has_other) out.push_back(object("enemy", ObjectClass::kAgent, other, angle(rng)));
  if (has_waypoint) out.push_back(object("waypoint", ObjectClass::kObstacle, waypoint, 0));
  out.push_back(object("place", ObjectClass::kObstacle, place, 0));
  return true;
}

// A grid point near the way from a to b: at a fraction in [lo, hi] of it,
// moved sideways by at most `side` metres.
Point on_way(SplitMixRng& rng, Point a, Point b, double lo, double hi, double side) {
  const double t = rng.uniform(lo, hi), off = rng.uniform(-side, side);
  const double len = dist(a, b), ux = (b.x - a.x) / len, uy = (b.y - a.y) / len;
  return snap(Point{a.x + t * (b.x - a.x) - off * uy, a.y + t * (b.y - a.y) + off * ux});
}

// One attempt at a hard-family layout (geometry only; the teacher's check
// follows in generate_scenario).
bool hard_layout(const std::string& verb, SplitMixRng& rng, std::vector<ObjectSpec>& out) {
  out.clear();
  const Point place = anywhere(rng, kHardWallMargin);
  Point agent{}, other{}, waypoint{};
  bool has_other = false, has_waypoint = false;
  double way = 0;
  Point target = place;  // the agent's first target, which its heading turns away from
  if (verb == "go") {
    agent = around(rng, place, kHardMinWay, kHardMaxWay);
    way = dist(agent, place);
  } else if (verb == "go_via") {
    has_waypoint = true;
    agent = around(rng, place, 2.5, 6.5);
    const double to_place_x = place.x - agent.x, to_place_y = place.y - agent.y;
    if (rng.next() % 2 == 0) {
      // Behind the agent: on the far side of it from the place.
      waypoint = around(rng, agent, 1.5, 3.5);
      if ((waypoint.x - agent.x) * to_place_x + (waypoint.y - agent.y) * to_place_y >= 0) return false;
    } else {
      // Beyond the place, seen from the agent, off the straight way through it.
      waypoint = around(rng, place, 1.5, 3.5);
      if ((waypoint.x - place.x) * to_place_x + (waypoint.y - place.y) * to_place_y <= 0) return false;
      if (segment_distance(place, agent, waypoint) < 1.2) return false;
    }
    way = dist(agent, waypoint) + dist(waypoint, place);
    target = waypoint;
  } else if (verb == "follow") {
    has_other = true;
    agent = around(rng, place, 4.0, kHardMaxWay);
    other = on_way(rng, agent, place, 0.35, 0.7, 0.8);  // the leader on the way, ahead
    if (dist(other, place) < 1.5 || dist(agent, other) < 1.5) return false;
    way = dist(agent, place);
    target = other;
  } else if (verb == "intercept") {
    has_other = true;
    other = around(rng, place, 3.5, 7.0);
    agent = around(rng, other, 2.0, kHardMaxWay);
    if (dist(agent, place) < 2.5) return false;
    way = dist(agent, other);
    target = other;
  } else if (verb == "avoid") {
    has_other = true;
    agent = around(rng, place, 4.0, kHardMaxWay);
    other = on_way(rng, agent, place, 0.3, 0.7, 0.6);  // the enemy in the path
    if (dist(other, place) < 1.5 || dist(agent, other) < 1.5) return false;
    way = dist(agent, place);
  } else {  // meet
    has_other = true;
    agent = around(rng, place, kHardMinWay, kHardMaxWay);
    other = on_way(rng, agent, place, 0.3, 0.7, 1.0);  // the other agent in the path
    way = dist(agent, place);
  }
  if (way < kHardMinWay || way > kHardMaxWay) return false;
  if (!separated({agent, place}, has_other ? &other : nullptr, has_waypoint ? &waypoint : nullptr,
                 kHardWallMargin)) {
    return false;
  }
  // The heading: at least π/2 away from the bearing of the first target.
  const double heading = angle(rng);
  if (std::abs(normalize_angle(heading - std::atan2(target.y - agent.y, target.x - agent.x))) <
      std::numbers::pi / 2) {
    return false;
  }
  out.push_back(object("person", ObjectClass::kAgent, agent, heading));
  if (has_other) out.push_back(object("enemy", ObjectClass::kAgent, other, angle(rng)));
  if (has_waypoint) out.push_back(object("waypoint", ObjectClass::kObstacle, waypoint, 0));
  out.push_back(object("place", ObjectClass::kObstacle, place, 0));
  return true;
}

// The scripted teacher succeeds on the scenario within kTeacherMaxActions.
bool teacher_solves(const Scenario& s) {
  auto scene = make_scene(s);
  const auto binding = bind_roles(s, s.verb);
  if (!scene || !binding) return false;
  SymbolTable symbols;
  const RelationExtractor extractor(scene->objects, symbols);
  auto t = demonstrate(*scene, s.verb, *binding, extractor);
  if (!t) return false;
  auto verdict = validate(s.verb, t->states(), symbols, *binding);
  return verdict && verdict->label == Label::kSuccess;
}

}  // namespace

std::string_view family_name(ScenarioFamily family) {
  return family == ScenarioFamily::kHard ? "hard" : "teacher";
}

std::optional<ScenarioFamily> parse_family(std::string_view name) {
  if (name == "teacher") return ScenarioFamily::kTeacher;
  if (name == "hard") return ScenarioFamily::kHard;
  return std::nullopt;
}

Result<Scenario> generate_scenario(const std::string& verb, std::uint64_t seed, std::uint64_t index,
                                   ScenarioFamily family) {
  if (find_verb(verb) == nullptr) {
    return Error{"unknown verb '" + verb + "' (known: go, go_via, follow, intercept, avoid, meet)", "verb"};
  }
  // Seeded per scenario, so that scenario i depends only on (seed, i); the
  // hard family's stream is another one.
  std::uint64_t stream = seed * 0x9E3779B97F4A7C15ull ^ (index + 1) * 0xD1B54A32D192ED03ull;
  if (family == ScenarioFamily::kHard) stream = splitmix64_mix(stream ^ 0x68617264ull);  // "hard"
  SplitMixRng rng(stream);
  Scenario s;
  s.verb = verb;
  const std::string prefix = family == ScenarioFamily::kHard ? "generated-hard:" : "generated:";
  s.source = prefix + verb + ":" + std::to_string(seed) + "#" + std::to_string(index);
  if (family == ScenarioFamily::kTeacher) {
    // Rejection sampling; each layout's acceptance rate is well above 1 %.
    while (!layout(verb, rng, s.objects)) {
    }
    return s;
  }
  init_physics();
  do {
    while (!hard_layout(verb, rng, s.objects)) {
    }
  } while (!teacher_solves(s));
  return s;
}

Result<std::vector<Scenario>> generate_scenarios(const std::string& verb, std::size_t count, std::uint64_t seed,
                                                 ScenarioFamily family) {
  std::vector<Scenario> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    auto s = generate_scenario(verb, seed, i, family);
    if (!s) return s.error();
    out.push_back(std::move(s).value());
  }
  return out;
}

}  // namespace verbd::sim
