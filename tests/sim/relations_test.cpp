// The relation table's geometry: bearings (ahead, behind, left, right, the
// π/4 ± 0.1 boundaries), collisions, distance changes with tolerance, and
// extraction from uploaded tracks without a Box2D world.
#include "core/sim/relations.h"
#include "core/sim/scenario.h"
#include "core/sim/tracks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <numbers>
#include <set>

namespace verbd::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Where an object lies at `theta` from an agent at the origin facing `heading`.
ObjectState at_bearing(double heading, double theta, double dist) {
  return {dist * std::cos(heading + theta), dist * std::sin(heading + theta), 0, 0, 0, 0};
}

TEST(BearingRelation, StraightAheadBehindLeftRight) {
  EXPECT_EQ(bearing_relation(0), Relation::kInFrontOf);
  EXPECT_EQ(bearing_relation(kPi), Relation::kBehind);
  EXPECT_EQ(bearing_relation(-kPi), Relation::kBehind);
  EXPECT_EQ(bearing_relation(kPi / 2), Relation::kRightOf);
  EXPECT_EQ(bearing_relation(-kPi / 2), Relation::kLeftOf);
}

TEST(BearingRelation, FrontBoundaryAtQuarterPiMinusMargin) {
  const double edge = kPi / 4 - kSectorMargin;
  EXPECT_EQ(bearing_relation(edge - 1e-6), Relation::kInFrontOf);
  EXPECT_EQ(bearing_relation(edge + 1e-6), Relation::kRightOf);
  EXPECT_EQ(bearing_relation(-edge + 1e-6), Relation::kInFrontOf);
  EXPECT_EQ(bearing_relation(-edge - 1e-6), Relation::kLeftOf);
  // π/4 itself, and π/4 + 0.1, are already to the side.
  EXPECT_EQ(bearing_relation(kPi / 4), Relation::kRightOf);
  EXPECT_EQ(bearing_relation(kPi / 4 + 0.1), Relation::kRightOf);
}

TEST(BearingRelation, BehindBoundaryAtThreeQuarterPiPlusMargin) {
  const double edge = 3 * kPi / 4 + kSectorMargin;
  EXPECT_EQ(bearing_relation(edge + 1e-6), Relation::kBehind);
  EXPECT_EQ(bearing_relation(edge - 1e-6), Relation::kRightOf);
  EXPECT_EQ(bearing_relation(-edge - 1e-6), Relation::kBehind);
  EXPECT_EQ(bearing_relation(-edge + 1e-6), Relation::kLeftOf);
  EXPECT_EQ(bearing_relation(3 * kPi / 4), Relation::kRightOf);
}

TEST(BearingRelation, AnglesAreNormalised) {
  EXPECT_EQ(bearing_relation(2 * kPi + 0.1), Relation::kInFrontOf);
  EXPECT_EQ(bearing_relation(-2 * kPi + kPi / 2), Relation::kRightOf);
  EXPECT_NEAR(normalize_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(normalize_angle(-kPi), kPi, 1e-12);
}

TEST(RelativeBearing, UsesTheAgentsHeading) {
  const ObjectState agent{0, 0, kPi / 2, 0, 0, 0};  // facing +y
  EXPECT_NEAR(relative_bearing(agent, {0, 3, 0, 0, 0, 0}), 0, 1e-12);
  EXPECT_NEAR(relative_bearing(agent, {-3, 0, 0, 0, 0, 0}), kPi / 2, 1e-12);
  EXPECT_NEAR(std::fabs(relative_bearing(agent, {0, -3, 0, 0, 0, 0})), kPi, 1e-12);
}

class ExtractorTest : public ::testing::Test {
 protected:
  ExtractorTest()
      : extractor({{"person", ObjectClass::kAgent, 0.25}, {"place", ObjectClass::kObstacle, 0.5}}, symbols) {}
  std::vector<std::string> names(const State& s) const {
    std::vector<std::string> out;
    for (PropId p : s.props()) out.push_back(symbols.name(p));
    std::sort(out.begin(), out.end());
    return out;
  }
  SymbolTable symbols;
  RelationExtractor extractor;
};

TEST_F(ExtractorTest, BearingsAtTheBoundariesThroughTheExtractor) {
  const double heading = 0.7;
  const ObjectState agent{0, 0, heading, 0, 0, 0};
  struct Case {
    double theta;
    const char* expected;
  };
  const Case cases[] = {{0, "InFrontOf(person,place)"},
                        {kPi / 4 - 0.1 - 1e-3, "InFrontOf(person,place)"},
                        {kPi / 4 - 0.1 + 1e-3, "RightOf(person,place)"},
                        {-(kPi / 4 - 0.1) - 1e-3, "LeftOf(person,place)"},
                        {3 * kPi / 4 + 0.1 - 1e-3, "RightOf(person,place)"},
                        {3 * kPi / 4 + 0.1 + 1e-3, "Behind(person,place)"},
                        {-(3 * kPi / 4 + 0.1) + 1e-3, "LeftOf(person,place)"},
                        {kPi, "Behind(person,place)"}};
  for (const Case& c : cases) {
    const State s = extractor.extract({agent, at_bearing(heading, c.theta, 3.0)}, nullptr, nullptr);
    EXPECT_EQ(names(s), std::vector<std::string>{c.expected}) << "theta " << c.theta;
  }
}

TEST_F(ExtractorTest, ObstaclesHaveNoBearingRelations) {
  const State s = extractor.extract({{0, 0, 0, 0, 0, 0}, {3, 0, 0, 0, 0, 0}}, nullptr, nullptr);
  // The agent's bearing to the place is there (the loop below has something
  // to look at), the place's to the agent is not.
  ASSERT_FALSE(names(s).empty());
  EXPECT_TRUE(s.contains(*extractor.prop(Relation::kInFrontOf, 0, 1)));
  for (const std::string& n : names(s)) EXPECT_EQ(n.find("(place,person)"), std::string::npos) << n;
}

TEST_F(ExtractorTest, CollisionIsSymmetricAndSuppressesBearings) {
  const State s = extractor.extract({{0, 0, 0, 0, 0, 0}, {0.7, 0, 0, 0, 0, 0}}, nullptr, nullptr);
  EXPECT_EQ(names(s), (std::vector<std::string>{"Collision(person,place)", "Collision(place,person)"}));
}

TEST_F(ExtractorTest, CollisionAtTheTouchingDistance) {
  const double touch = 0.25 + 0.5 + kContactSlop;
  const State in = extractor.extract({{0, 0, 0, 0, 0, 0}, {touch - 1e-4, 0, 0, 0, 0, 0}}, nullptr, nullptr);
  const State out = extractor.extract({{0, 0, 0, 0, 0, 0}, {touch + 1e-4, 0, 0, 0, 0, 0}}, nullptr, nullptr);
  EXPECT_TRUE(in.contains(*extractor.prop(Relation::kCollision, 0, 1)));
  EXPECT_FALSE(out.contains(*extractor.prop(Relation::kCollision, 0, 1)));
}

TEST_F(ExtractorTest, CollisionsSeenDuringTheActionCount) {
  const CollisionMatrix during = {0, 1, 1, 0};
  const State s = extractor.extract({{0, 0, 0, 0, 0, 0}, {5, 0, 0, 0, 0, 0}}, nullptr, &during);
  EXPECT_TRUE(s.contains(*extractor.prop(Relation::kCollision, 0, 1)));
  EXPECT_TRUE(s.contains(*extractor.prop(Relation::kCollision, 1, 0)));
}

TEST_F(ExtractorTest, DistanceChangesUseATolerance) {
  const std::vector<ObjectState> before = {{0, 0, 0, 0, 0, 0}, {3, 0, 0, 0, 0, 0}};
  auto after = [](double x) { return std::vector<ObjectState>{{x, 0, 0, 0, 0, 0}, {3, 0, 0, 0, 0, 0}}; };
  const PropId dec = *extractor.prop(Relation::kDistanceDecreased, 0, 1);
  const PropId inc = *extractor.prop(Relation::kDistanceIncreased, 0, 1);
  const PropId same = *extractor.prop(Relation::kDistanceConstant, 0, 1);
  const auto a = after(0.1), b = after(-0.1), c = after(kDistanceTolerance * 0.5);
  EXPECT_TRUE(extractor.extract(a, &before, nullptr).contains(dec));
  EXPECT_TRUE(extractor.extract(b, &before, nullptr).contains(inc));
  // A drift below the tolerance is constant, not a decrease.
  EXPECT_TRUE(extractor.extract(c, &before, nullptr).contains(same));
  EXPECT_FALSE(extractor.extract(c, &before, nullptr).contains(dec));
  // Both orders of the pair get the relation.
  EXPECT_TRUE(extractor.extract(a, &before, nullptr).contains(*extractor.prop(Relation::kDistanceDecreased, 1, 0)));
  // No Distance* relation without a previous step.
  EXPECT_FALSE(extractor.extract(a, nullptr, nullptr).contains(same));
}

TEST_F(ExtractorTest, PropIsNulloptWhereTheTableProducesNothing) {
  EXPECT_FALSE(extractor.prop(Relation::kRightOf, 1, 0).has_value());  // obstacle first
  EXPECT_FALSE(extractor.prop(Relation::kCollision, 0, 0).has_value());
  EXPECT_TRUE(extractor.prop(Relation::kRightOf, 0, 1).has_value());
}

TEST(RelationTable, NamesAreDistinctAndComplete) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < kRelationTable.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kRelationTable[i].relation), i);
    names.insert(kRelationTable[i].name);
  }
  EXPECT_EQ(names.size(), kRelationTable.size());
}

TEST(ExtractStates, UploadedTracks) {
  SymbolTable symbols;
  const std::vector<TrackObject> objects = {{"r2", ObjectClass::kAgent, 0.25}, {"dock", ObjectClass::kObstacle, 0.5}};
  const std::vector<std::vector<ObjectState>> frames = {
      {{0, 0, 0, 0, 0, 0}, {2, 0, 0, 0, 0, 0}},
      {{0.6, 0, 0, 0, 0, 0}, {2, 0, 0, 0, 0, 0}},
      {{1.4, 0, 0, 0, 0, 0}, {2, 0, 0, 0, 0, 0}},
  };
  auto states = extract_states(objects, frames, symbols);
  ASSERT_TRUE(states.ok()) << states.error().describe();
  ASSERT_EQ(states->size(), 3u);
  EXPECT_TRUE((*states)[0].contains(*symbols.find("InFrontOf(r2,dock)")));
  EXPECT_TRUE((*states)[1].contains(*symbols.find("DistanceDecreased(r2,dock)")));
  EXPECT_TRUE((*states)[2].contains(*symbols.find("Collision(r2,dock)")));
  EXPECT_FALSE((*states)[2].contains(*symbols.find("InFrontOf(r2,dock)")));
}

TEST(ExtractStates, ErrorsNameTheField) {
  SymbolTable symbols;
  const std::vector<TrackObject> objects = {{"a", ObjectClass::kAgent, 0.25}, {"b", ObjectClass::kAgent, 0.25}};
  auto short_frame = extract_states(objects, {{{0, 0, 0, 0, 0, 0}}}, symbols);
  ASSERT_FALSE(short_frame.ok());
  EXPECT_EQ(short_frame.error().where, "frames[0]");
  auto nan = extract_states(objects, {{{0, 0, 0, 0, 0, 0}, {1, std::nan(""), 0, 0, 0, 0}}}, symbols);
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().where, "frames[0][1].y");
  auto dup = extract_states({{"a", ObjectClass::kAgent, 0.25}, {"a", ObjectClass::kAgent, 0.25}}, {}, symbols);
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.error().where, "objects[1].name");
  auto radius = extract_states({{"a", ObjectClass::kAgent, -1}}, {}, symbols);
  ASSERT_FALSE(radius.ok());
  EXPECT_EQ(radius.error().where, "objects[0].radius");
}

}  // namespace
}  // namespace verbd::sim

namespace verbd::sim {
namespace {

TEST(TracksJson, RoundTripAndExtraction) {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "objects": [{"name": "r2", "className": "agent"}, {"name": "dock", "className": "obstacle"}],
    "frames": [[{"x": 0, "y": 0}, {"x": 2, "y": 0}],
               [{"x": 1.4, "y": 0, "heading": 0.5}, {"x": 2, "y": 0}]]})");
  auto t = tracks_from_json(j);
  ASSERT_TRUE(t.ok()) << t.error().describe();
  EXPECT_DOUBLE_EQ(t->objects[1].radius, kObstacleRadius);
  EXPECT_DOUBLE_EQ(t->frames[1][0].heading, 0.5);
  auto back = tracks_from_json(tracks_to_json(*t));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->frames, t->frames);
  SymbolTable symbols;
  auto states = states_from_tracks(*t, symbols);
  ASSERT_TRUE(states.ok());
  EXPECT_TRUE((*states)[1].contains(*symbols.find("Collision(r2,dock)")));
}

TEST(TracksJson, ErrorsNameTheField) {
  auto bad = [](const char* text) { return tracks_from_json(nlohmann::json::parse(text)); };
  EXPECT_EQ(bad(R"({"frames": []})").error().where, "objects");
  EXPECT_EQ(bad(R"({"objects": [{"name": "a", "className": "cat"}], "frames": []})").error().where,
            "objects[0].className");
  EXPECT_EQ(bad(R"({"objects": [{"name": "a", "className": "agent"}], "frames": [[{"x": 1}]]})").error().where,
            "frames[0][0].y");
  EXPECT_EQ(bad(R"({"objects": [{"name": "a", "className": "agent"}], "frames": [[{"x": 1, "y": "2"}]]})")
                .error()
                .where,
            "frames[0][0].y");
  EXPECT_EQ(bad(R"({"objects": [], "frames": {}})").error().where, "frames");
  EXPECT_FALSE(bad("[1, 2]").ok());
}

}  // namespace
}  // namespace verbd::sim
