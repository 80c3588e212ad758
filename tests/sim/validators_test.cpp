// The verb validators on hand-built relational traces: all three outcomes of
// every verb and the edge cases of DESIGN.md §2 / issue 4.
#include "core/sim/validators.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

namespace verbd::sim {
namespace {

class ValidatorTest : public ::testing::Test {
 protected:
  // One state per list of proposition strings.
  Pmts trace(std::initializer_list<std::vector<std::string>> steps) {
    Pmts out;
    for (const auto& step : steps) {
      std::vector<PropId> ids;
      for (const std::string& p : step) ids.push_back(symbols.intern(p));
      out.emplace_back(ids);
    }
    return out;
  }
  Verdict judge(const std::string& verb, const Pmts& t, const RoleBinding& b) {
    auto v = validate(verb, t, symbols, b);
    EXPECT_TRUE(v.ok()) << (v.ok() ? "" : v.error().describe());
    return v.ok() ? *v : Verdict{};
  }
  SymbolTable symbols;
  const RoleBinding go_roles{{"agent", "person"}, {"place", "place"}};
  const RoleBinding via_roles{{"agent", "person"}, {"waypoint", "waypoint"}, {"place", "place"}};
  const RoleBinding follow_roles{{"agent", "person"}, {"leader", "enemy"}, {"place", "place"}};
  const RoleBinding enemy_roles{{"agent", "person"}, {"enemy", "enemy"}, {"place", "place"}};
  const RoleBinding meet_roles{{"agent", "person"}, {"other", "enemy"}, {"place", "place"}};
  const std::string at = "Collision(person,place)";
  const std::string at_rev = "Collision(place,person)";
  const std::string wp = "Collision(person,waypoint)";
  const std::string enemy_at = "Collision(enemy,place)";
  const std::string touch = "Collision(person,enemy)";
  const std::string touch_rev = "Collision(enemy,person)";
  const std::string noise = "DistanceDecreased(person,place)";
};

TEST_F(ValidatorTest, GoSuccessViolationNeither) {
  EXPECT_EQ(judge("go", trace({{noise}, {noise}, {at}, {at}}), go_roles), (Verdict{Label::kSuccess, 2}));
  EXPECT_EQ(judge("go", trace({{}, {at}, {at}, {noise}}), go_roles), (Verdict{Label::kViolation, 3}));
  EXPECT_EQ(judge("go", trace({{}, {noise}, {}}), go_roles), (Verdict{Label::kNeither, 2}));
}

TEST_F(ValidatorTest, GoReadsCollisionInEitherOrder) {
  EXPECT_EQ(judge("go", trace({{}, {at_rev}}), go_roles).label, Label::kSuccess);
}

TEST_F(ValidatorTest, GoLeavingThenReturningIsStillAViolation) {
  EXPECT_EQ(judge("go", trace({{at}, {}, {at}, {at}}), go_roles), (Verdict{Label::kViolation, 1}));
}

TEST_F(ValidatorTest, GoArrivingInTheLastStepSucceeds) {
  EXPECT_EQ(judge("go", trace({{}, {}, {at}}), go_roles), (Verdict{Label::kSuccess, 2}));
}

TEST_F(ValidatorTest, EmptyTraceIsNeitherAtStepMinusOne) {
  EXPECT_EQ(judge("go", Pmts{}, go_roles), (Verdict{Label::kNeither, -1}));
}

TEST_F(ValidatorTest, GoViaOutcomes) {
  EXPECT_EQ(judge("go_via", trace({{}, {wp}, {}, {at}, {at}}), via_roles), (Verdict{Label::kSuccess, 3}));
  // The place before the waypoint.
  EXPECT_EQ(judge("go_via", trace({{}, {at}, {wp}, {at}}), via_roles), (Verdict{Label::kViolation, 1}));
  // Leaving the place after reaching it (waypoint first).
  EXPECT_EQ(judge("go_via", trace({{wp}, {at}, {}, {at}}), via_roles), (Verdict{Label::kViolation, 2}));
  // The waypoint only.
  EXPECT_EQ(judge("go_via", trace({{}, {wp}, {}}), via_roles), (Verdict{Label::kNeither, 2}));
}

TEST_F(ValidatorTest, GoViaWaypointAndPlaceInTheSameStepCountsAsInOrder) {
  EXPECT_EQ(judge("go_via", trace({{}, {wp, at}, {at}}), via_roles), (Verdict{Label::kSuccess, 1}));
}

TEST_F(ValidatorTest, FollowOutcomes) {
  EXPECT_EQ(judge("follow", trace({{}, {enemy_at}, {enemy_at}, {enemy_at, at}}), follow_roles),
            (Verdict{Label::kSuccess, 3}));
  // Arriving before the leader.
  EXPECT_EQ(judge("follow", trace({{}, {at}, {at, enemy_at}}), follow_roles), (Verdict{Label::kViolation, 1}));
  // Leaving after arriving.
  EXPECT_EQ(judge("follow", trace({{enemy_at}, {enemy_at, at}, {enemy_at}}), follow_roles),
            (Verdict{Label::kViolation, 2}));
  EXPECT_EQ(judge("follow", trace({{}, {enemy_at}, {enemy_at}}), follow_roles), (Verdict{Label::kNeither, 2}));
}

TEST_F(ValidatorTest, FollowArrivingInTheLeadersStepCountsAsAfter) {
  EXPECT_EQ(judge("follow", trace({{}, {enemy_at, at}}), follow_roles), (Verdict{Label::kSuccess, 1}));
}

TEST_F(ValidatorTest, FollowLeaderMayLeaveAfterTheAgentArrived) {
  EXPECT_EQ(judge("follow", trace({{enemy_at}, {at}, {at}}), follow_roles).label, Label::kSuccess);
}

TEST_F(ValidatorTest, InterceptOutcomes) {
  EXPECT_EQ(judge("intercept", trace({{}, {}, {touch}, {enemy_at}}), enemy_roles), (Verdict{Label::kSuccess, 2}));
  EXPECT_EQ(judge("intercept", trace({{touch_rev}}), enemy_roles), (Verdict{Label::kSuccess, 0}));
  EXPECT_EQ(judge("intercept", trace({{}, {enemy_at}, {touch}}), enemy_roles), (Verdict{Label::kViolation, 1}));
  EXPECT_EQ(judge("intercept", trace({{}, {noise}}), enemy_roles), (Verdict{Label::kNeither, 1}));
}

TEST_F(ValidatorTest, InterceptInTheStepTheEnemyArrivesCountsAsInterception) {
  EXPECT_EQ(judge("intercept", trace({{}, {touch, enemy_at}}), enemy_roles), (Verdict{Label::kSuccess, 1}));
}

TEST_F(ValidatorTest, AvoidOutcomes) {
  EXPECT_EQ(judge("avoid", trace({{}, {noise}, {at}}), enemy_roles), (Verdict{Label::kSuccess, 2}));
  EXPECT_EQ(judge("avoid", trace({{}, {touch}, {at}}), enemy_roles), (Verdict{Label::kViolation, 1}));
  // A touch after reaching the place still violates.
  EXPECT_EQ(judge("avoid", trace({{at}, {at, touch_rev}}), enemy_roles), (Verdict{Label::kViolation, 1}));
  EXPECT_EQ(judge("avoid", trace({{}, {}}), enemy_roles), (Verdict{Label::kNeither, 1}));
}

TEST_F(ValidatorTest, AvoidTouchInTheStepOfArrivalIsAViolation) {
  EXPECT_EQ(judge("avoid", trace({{}, {at, touch}}), enemy_roles), (Verdict{Label::kViolation, 1}));
}

TEST_F(ValidatorTest, AvoidWithAWaypointRoleAlsoAvoidsTheWaypoint) {
  RoleBinding b = enemy_roles;
  b.emplace_back("waypoint", "waypoint");
  EXPECT_EQ(judge("avoid", trace({{}, {wp}, {at}}), b), (Verdict{Label::kViolation, 1}));
  EXPECT_EQ(judge("avoid", trace({{}, {wp}, {at}}), enemy_roles).label, Label::kSuccess);
}

TEST_F(ValidatorTest, MeetOutcomes) {
  EXPECT_EQ(judge("meet", trace({{}, {enemy_at}, {enemy_at, at}, {enemy_at, at}}), meet_roles),
            (Verdict{Label::kSuccess, 2}));
  // The agent leaves after both were at the place.
  EXPECT_EQ(judge("meet", trace({{}, {enemy_at, at}, {enemy_at}}), meet_roles), (Verdict{Label::kViolation, 2}));
  // The agent waits at the place but the other never comes.
  EXPECT_EQ(judge("meet", trace({{at}, {at}, {at}}), meet_roles), (Verdict{Label::kNeither, 2}));
  // The agent leaving before the other came is no meeting broken: neither.
  EXPECT_EQ(judge("meet", trace({{at}, {}, {enemy_at}}), meet_roles), (Verdict{Label::kNeither, 2}));
}

TEST_F(ValidatorTest, MeetSuccessStepIsTheStartOfTheFinalMeeting) {
  // The other leaves and comes back; the agent stays.
  EXPECT_EQ(judge("meet", trace({{enemy_at, at}, {at}, {enemy_at, at}}), meet_roles),
            (Verdict{Label::kSuccess, 2}));
}

TEST_F(ValidatorTest, ErrorsNameTheVerbOrTheMissingRole) {
  auto unknown = validate("dance", Pmts{}, symbols, go_roles);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("dance"), std::string::npos);
  auto missing = validate("go_via", Pmts{}, symbols, go_roles);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("waypoint"), std::string::npos);
}

TEST_F(ValidatorTest, PropositionsNeverInternedAreFalse) {
  // A symbol table that never saw Collision(person,place): nothing crashes, neither.
  SymbolTable empty;
  auto v = validate("go", Pmts(3), empty, go_roles);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->label, Label::kNeither);
}

TEST(LabelName, Names) {
  EXPECT_STREQ(label_name(Label::kSuccess), "success");
  EXPECT_STREQ(label_name(Label::kViolation), "violation");
  EXPECT_STREQ(label_name(Label::kNeither), "neither");
}

}  // namespace
}  // namespace verbd::sim
