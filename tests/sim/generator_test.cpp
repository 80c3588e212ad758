// The seeded scenario generator: determinism, layouts inside the room with
// minimum separations, YAML round trip, and per-verb structure.
#include "core/sim/generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/sim/relations.h"
#include "core/sim/scenario_yaml.h"
#include "core/sim/world.h"

namespace verbd::sim {
namespace {

TEST(Generator, SameSeedSameScenariosAndIndexIndependence) {
  auto a = generate_scenarios("go_via", 20, 7), b = generate_scenarios("go_via", 20, 7);
  ASSERT_TRUE(a.ok() && b.ok());
  auto c = generate_scenarios("go_via", 5, 7);
  for (std::size_t i = 0; i < 20; ++i) {
    ASSERT_EQ((*a)[i].objects.size(), (*b)[i].objects.size());
    for (std::size_t k = 0; k < (*a)[i].objects.size(); ++k) EXPECT_EQ((*a)[i].objects[k].start, (*b)[i].objects[k].start);
  }
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ((*c)[i].objects[0].start, (*a)[i].objects[0].start);
  auto other = generate_scenarios("go_via", 1, 8);
  EXPECT_NE((*other)[0].objects[0].start, (*a)[0].objects[0].start);
}

TEST(Generator, EveryVerbBindsItsRolesAndRespectsTheLayoutRules) {
  for (const VerbInfo& v : verbs()) {
    auto scenarios = generate_scenarios(v.name, 100, 3);
    ASSERT_TRUE(scenarios.ok());
    for (const Scenario& s : *scenarios) {
      EXPECT_EQ(s.verb, v.name);
      EXPECT_TRUE(validate_scenario(s).ok()) << s.source;
      EXPECT_TRUE(bind_roles(s, v.name).has_value()) << s.source;
      EXPECT_TRUE(make_scene(s).ok());
      for (std::size_t i = 0; i < s.objects.size(); ++i) {
        const ObjectState& p = s.objects[i].start;
        EXPECT_GE(p.x, 3.0 - 1e-9);
        EXPECT_LE(p.x, kRoomSize - 3.0 + 1e-9);
        EXPECT_GE(p.y, 3.0 - 1e-9);
        EXPECT_LE(p.y, kRoomSize - 3.0 + 1e-9);
        for (std::size_t j = i + 1; j < s.objects.size(); ++j) {
          const ObjectState& q = s.objects[j].start;
          EXPECT_GE(std::hypot(p.x - q.x, p.y - q.y), kMinSeparation - 1e-9) << s.source;
        }
      }
    }
  }
}

TEST(Generator, YamlRoundTripIsExact) {
  auto scenarios = generate_scenarios("intercept", 30, 11);
  ASSERT_TRUE(scenarios.ok());
  auto back = parse_scenarios_yaml(scenarios_to_yaml(*scenarios), "gen.yaml", "");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  ASSERT_EQ(back->size(), scenarios->size());
  for (std::size_t i = 0; i < back->size(); ++i) {
    EXPECT_EQ((*back)[i].verb, "intercept");
    for (std::size_t k = 0; k < (*back)[i].objects.size(); ++k) {
      EXPECT_EQ((*back)[i].objects[k].start, (*scenarios)[i].objects[k].start) << i << " " << k;
      EXPECT_EQ((*back)[i].objects[k].name, (*scenarios)[i].objects[k].name);
    }
  }
}

// The generator's numbers are part of the experiments: the same (verb, seed,
// index) must give the same layout bit for bit, so that generated teaching
// and generalization runs stay comparable across versions. The digest is of
// the scenarios the generator produced before it moved onto core/qual/random.h.
std::uint64_t layout_digest(const std::string& verb, std::uint64_t seed, std::size_t count) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  auto mix = [&](std::uint64_t v) {
    for (int b = 0; b < 8; ++b) {
      h ^= (v >> (8 * b)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  auto scenarios = generate_scenarios(verb, count, seed);
  EXPECT_TRUE(scenarios.ok());
  if (!scenarios.ok()) return 0;
  for (const Scenario& s : *scenarios) {
    mix(s.objects.size());
    for (const ObjectSpec& o : s.objects) {
      for (char c : o.name) mix(static_cast<unsigned char>(c));
      mix(std::bit_cast<std::uint64_t>(o.start.x));
      mix(std::bit_cast<std::uint64_t>(o.start.y));
      mix(std::bit_cast<std::uint64_t>(o.start.heading));
      mix(std::bit_cast<std::uint64_t>(o.radius));
    }
  }
  return h;
}

TEST(Generator, LayoutsAreThoseOfEarlierVersions) {
  const std::pair<const char*, std::uint64_t> expected[] = {
      {"go", 0xcacab682ef5a902cull},        {"go_via", 0xb6b98955ce72eff2ull},
      {"follow", 0x4fab611e8266a5beull},    {"intercept", 0x3e50d5067e28fa3cull},
      {"avoid", 0x6c3a5fa7a585f07cull},     {"meet", 0xa237cfa72ac6a923ull},
  };
  for (const auto& [verb, digest] : expected) {
    std::uint64_t h = 0;
    for (std::uint64_t seed : {1ull, 7ull, 42ull}) h = h * 31 + layout_digest(verb, seed, 25);
    EXPECT_EQ(h, digest) << verb << ": 0x" << std::hex << h;
  }
}

// ---------------------------------------------------------------- hard family

constexpr ScenarioFamily kHard = ScenarioFamily::kHard;

const ObjectSpec& named(const Scenario& s, const std::string& name) {
  for (const ObjectSpec& o : s.objects) {
    if (o.name == name) return o;
  }
  ADD_FAILURE() << s.source << " has no " << name;
  return s.objects.front();
}
double distance(const ObjectState& a, const ObjectState& b) { return std::hypot(a.x - b.x, a.y - b.y); }
// Distance from p to the segment ab.
double off_way(const ObjectState& p, const ObjectState& a, const ObjectState& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  const double t = std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

TEST(HardFamily, SameSeedSameScenariosIndexIndependenceAndItsOwnStream) {
  auto a = generate_scenarios("go_via", 8, 7, kHard), b = generate_scenarios("go_via", 8, 7, kHard);
  auto c = generate_scenarios("go_via", 3, 7, kHard);
  auto teacher = generate_scenarios("go_via", 8, 7);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok() && teacher.ok());
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ((*a)[i].source, "generated-hard:go_via:7#" + std::to_string(i));
    for (std::size_t k = 0; k < (*a)[i].objects.size(); ++k) EXPECT_EQ((*a)[i].objects[k].start, (*b)[i].objects[k].start);
    EXPECT_NE((*a)[i].objects[0].start, (*teacher)[i].objects[0].start);
  }
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ((*c)[i].objects[0].start, (*a)[i].objects[0].start);
}

TEST(HardFamily, FamilyNamesRoundTrip) {
  for (const std::string& name : kFamilyNames) EXPECT_EQ(family_name(*parse_family(name)), name);
  EXPECT_FALSE(parse_family("easy").has_value());
}

// The shape the family promises, per verb: the whole room but the margin,
// ways of 3 to 9 m, the agent's back half turned to its first target,
// go_via's waypoint behind the agent or beyond the place (both occur),
// avoid's enemy and meet's other agent in the path, follow's leader on it.
TEST(HardFamily, LayoutsHaveTheFamilysShape) {
  constexpr std::size_t kCount = 25;
  for (const VerbInfo& v : verbs()) {
    auto scenarios = generate_scenarios(v.name, kCount, 3, kHard);
    ASSERT_TRUE(scenarios.ok());
    double longest = 0, outer = kRoomSize;  // the longest way; the smallest distance to a wall
    std::size_t behind = 0, beyond = 0;
    for (const Scenario& s : *scenarios) {
      ASSERT_TRUE(validate_scenario(s).ok()) << s.source;
      ASSERT_TRUE(bind_roles(s, v.name).has_value()) << s.source;
      for (std::size_t i = 0; i < s.objects.size(); ++i) {
        const ObjectState& p = s.objects[i].start;
        outer = std::min({outer, p.x, p.y, kRoomSize - p.x, kRoomSize - p.y});
        for (std::size_t j = i + 1; j < s.objects.size(); ++j) {
          EXPECT_GE(distance(p, s.objects[j].start), kMinSeparation - 1e-9) << s.source;
        }
      }
      const ObjectState& me = named(s, "person").start;
      const ObjectState& place = named(s, "place").start;
      const std::string name = v.name;
      const ObjectState& target = name == "go_via"                                             ? named(s, "waypoint").start
                                  : name == "follow" || name == "intercept" ? named(s, "enemy").start
                                                                                               : place;
      double way = name == "intercept" ? distance(me, target) : distance(me, place);
      if (name == "go_via") {
        const ObjectState& wp = named(s, "waypoint").start;
        way = distance(me, wp) + distance(wp, place);
        const double along_me = (wp.x - me.x) * (place.x - me.x) + (wp.y - me.y) * (place.y - me.y);
        const double along_place = (wp.x - place.x) * (place.x - me.x) + (wp.y - place.y) * (place.y - me.y);
        if (along_me < 0) ++behind;
        if (along_place > 0) ++beyond;
        EXPECT_TRUE(along_me < 0 || along_place > 0) << s.source;
      }
      EXPECT_GE(way, kHardMinWay - 1e-9) << s.source;
      EXPECT_LE(way, kHardMaxWay + 1e-9) << s.source;
      longest = std::max(longest, way);
      const double bearing = std::atan2(target.y - me.y, target.x - me.x);
      EXPECT_GE(std::abs(normalize_angle(me.heading - bearing)), std::numbers::pi / 2 - 1e-9) << s.source;
      if (name == "avoid" || name == "meet" || name == "follow") {
        const ObjectState& other = named(s, "enemy").start;
        EXPECT_LE(off_way(other, me, place), 1.0 + 0.15) << s.source;  // + the 0.2 m grid's rounding
        EXPECT_LT(distance(other, place), distance(me, place)) << s.source;
      }
    }
    EXPECT_GE(outer, kHardWallMargin - 1e-9) << v.name;
    EXPECT_LT(outer, 3.0) << v.name << ": uses the room beyond the teacher family's 3 m margin";
    EXPECT_GT(longest, 7.0) << v.name;
    if (std::string(v.name) == "go_via") {
      EXPECT_GT(behind, 0u);
      EXPECT_GT(beyond, 0u);
    }
  }
}

TEST(HardFamily, YamlRoundTripIsExact) {
  auto scenarios = generate_scenarios("avoid", 10, 11, kHard);
  ASSERT_TRUE(scenarios.ok());
  auto back = parse_scenarios_yaml(scenarios_to_yaml(*scenarios), "gen.yaml", "");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  ASSERT_EQ(back->size(), scenarios->size());
  for (std::size_t i = 0; i < back->size(); ++i) {
    for (std::size_t k = 0; k < (*back)[i].objects.size(); ++k) {
      EXPECT_EQ((*back)[i].objects[k].start, (*scenarios)[i].objects[k].start) << i << " " << k;
    }
  }
}

TEST(Generator, UnknownVerbIsAnError) {
  auto r = generate_scenarios("dance", 3, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "verb");
}

}  // namespace
}  // namespace verbd::sim
