// The contact rule: a recognized trace holding a contact over the verb's
// roles that no training demonstration held is rejected, unless the contact
// is the scene (it holds at every step).
#include "core/recognize/contact_rule.h"

#include <gtest/gtest.h>

#include "support/states.h"

namespace verbd {
namespace {

class ContactRuleTest : public ::testing::Test {
 protected:
  State S(std::initializer_list<const char*> names) { return testing::state_of(symbols, names); }
  SymbolTable symbols;
  ContactRule avoid{kContactRelations, {"agent", "enemy", "place"}};
};

TEST_F(ContactRuleTest, WatchesContactsOverRolesOnly) {
  EXPECT_TRUE(avoid.watches("Collision(agent,enemy)"));
  EXPECT_FALSE(avoid.watches("Collision(agent,rock)"));  // rock is no role
  EXPECT_FALSE(avoid.watches("InFrontOf(agent,enemy)"));  // not a contact
  EXPECT_FALSE(avoid.watches("Collision"));               // no arguments
  EXPECT_FALSE(ContactRule().watches("Collision(agent,enemy)"));
  EXPECT_FALSE(ContactRule().enabled());
}

TEST_F(ContactRuleTest, AnUnseenContactBreaksTheRuleUnlessItIsTheScene) {
  avoid.allow_trace({S({}), S({"Collision(agent,place)", "InFrontOf(agent,place)"})}, symbols);
  EXPECT_FALSE(avoid.forbidden("Collision(agent,place)"));
  EXPECT_TRUE(avoid.forbidden("Collision(agent,enemy)"));
  EXPECT_TRUE(avoid.breaks("Collision(agent,enemy)", false));
  EXPECT_FALSE(avoid.breaks("Collision(agent,enemy)", true));  // the scene

  const Pmts touched = {S({}), S({"Collision(agent,enemy)"}), S({"Collision(agent,place)"})};
  const auto p = avoid.first_break(touched, symbols);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(symbols.name(*p), "Collision(agent,enemy)");
  const Pmts scene = {S({"Collision(enemy,place)"}), S({"Collision(enemy,place)", "Collision(agent,place)"})};
  EXPECT_FALSE(avoid.first_break(scene, symbols).has_value());
  EXPECT_FALSE(ContactRule().first_break(touched, symbols).has_value());
}

TEST_F(ContactRuleTest, AContactHasNoDirection) {
  avoid.allow("Collision(agent,place)");
  EXPECT_FALSE(avoid.forbidden("Collision(place,agent)"));
  EXPECT_FALSE(avoid.forbidden("Collision(agent,place)"));
  EXPECT_TRUE(avoid.forbidden("Collision(enemy,place)"));
}

}  // namespace
}  // namespace verbd
