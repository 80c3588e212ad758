#include "core/sim/generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/qual/random.h"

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
bool inside(Point p) {
  return p.x >= kWallMargin && p.x <= kRoomSize - kWallMargin && p.y >= kWallMargin && p.y <= kRoomSize - kWallMargin;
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
Point anywhere(SplitMixRng& rng) {
  return snap(Point{rng.uniform(kWallMargin, kRoomSize - kWallMargin), rng.uniform(kWallMargin, kRoomSize - kWallMargin)});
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

// One attempt at a layout; false when a constraint fails (the caller draws again).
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
  std::vector<Point> points = {agent, place};
  if (has_other) points.push_back(other);
  if (has_waypoint) points.push_back(waypoint);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!inside(points[i])) return false;
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      if (dist(points[i], points[j]) < kMinSeparation) return false;
    }
  }
  out.push_back(object("person", ObjectClass::kAgent, agent, angle(rng)));
  if (has_other) out.push_back(object("enemy", ObjectClass::kAgent, other, angle(rng)));
  if (has_waypoint) out.push_back(object("waypoint", ObjectClass::kObstacle, waypoint, 0));
  out.push_back(object("place", ObjectClass::kObstacle, place, 0));
  return true;
}

}  // namespace

Result<Scenario> generate_scenario(const std::string& verb, std::uint64_t seed, std::uint64_t index) {
  if (find_verb(verb) == nullptr) {
    return Error{"unknown verb '" + verb + "' (known: go, go_via, follow, intercept, avoid, meet)", "verb"};
  }
  // Seeded per scenario, so that scenario i depends only on (seed, i).
  SplitMixRng rng(seed * 0x9E3779B97F4A7C15ull ^ (index + 1) * 0xD1B54A32D192ED03ull);
  Scenario s;
  s.verb = verb;
  s.source = "generated:" + verb + ":" + std::to_string(seed) + "#" + std::to_string(index);
  // Rejection sampling; each layout's acceptance rate is well above 1 %.
  while (!layout(verb, rng, s.objects)) {
  }
  return s;
}

Result<std::vector<Scenario>> generate_scenarios(const std::string& verb, std::size_t count, std::uint64_t seed) {
  std::vector<Scenario> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    auto s = generate_scenario(verb, seed, i);
    if (!s) return s.error();
    out.push_back(std::move(s).value());
  }
  return out;
}

}  // namespace verbd::sim
