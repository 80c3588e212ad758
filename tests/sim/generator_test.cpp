// The seeded scenario generator: determinism, layouts inside the room with
// minimum separations, YAML round trip, and per-verb structure.
#include "core/sim/generator.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>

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

TEST(Generator, UnknownVerbIsAnError) {
  auto r = generate_scenarios("dance", 3, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "verb");
}

}  // namespace
}  // namespace verbd::sim
