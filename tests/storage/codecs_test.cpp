// The text codecs of stored columns (storage/codecs.h): relational traces,
// ids, bindings and timestamps.
#include <gtest/gtest.h>

#include "storage/codecs.h"

namespace verbd::storage {
namespace {

TEST(RelationalTrace, JsonRoundTripAndLift) {
  RelationalTrace t{{{"Collision(r2,home)", 0, 3}, {"Motion(r2,)", 1, 2}}, 4};
  auto back = relational_from_json(relational_to_json(t));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, t);
  auto l = lift(t, {{"agent", "r2"}, {"place", "home"}});
  EXPECT_EQ(l.fluents[0].prop, "Collision(agent,place)");
  EXPECT_EQ(l.fluents[1].prop, "Motion(agent,)");
  EXPECT_FALSE(relational_from_json("{\"length\":1}").ok());
  EXPECT_FALSE(relational_from_json("nonsense").ok());
}

TEST(Codecs, IdsBindingsAndRolesRoundTrip) {
  EXPECT_EQ(parse_ids(ids_json({3, 1, 7})), (std::vector<std::int64_t>{3, 1, 7}));
  EXPECT_TRUE(parse_ids("nonsense").empty());
  const RoleBinding b{{"agent", "r2"}, {"place", "home"}};
  EXPECT_EQ(parse_binding(binding_json(b)), b);
  EXPECT_EQ(parse_roles(roles_json({"agent", "place"})), (std::vector<std::string>{"agent", "place"}));
}

TEST(Codecs, TimestampsAreRfc3339UtcWithMilliseconds) {
  const std::string t = now_rfc3339();
  ASSERT_EQ(t.size(), 24u) << t;
  EXPECT_EQ(t[10], 'T');
  EXPECT_EQ(t[19], '.');
  EXPECT_EQ(t.back(), 'Z');
}

}  // namespace
}  // namespace verbd::storage
