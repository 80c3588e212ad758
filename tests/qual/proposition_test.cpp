// Propositions: parsing `Rel(a,b)`, the symbol table, role lifting and
// grounding, binding validation.
#include "core/qual/proposition.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/qual/symbol_table.h"

namespace verbd {
namespace {

using ::testing::HasSubstr;

TEST(Proposition, ParsesRelationAndArguments) {
  auto p = parse_proposition("Collision(person,place)");
  ASSERT_TRUE(p.ok()) << p.error().describe();
  EXPECT_EQ(p->relation, "Collision");
  EXPECT_EQ(p->args, (std::vector<std::string>{"person", "place"}));
  EXPECT_EQ(p->str(), "Collision(person,place)");
}

TEST(Proposition, KeepsAnEmptyArgument) {
  // Kerr's `Motion(wubble,)`: two arguments, the second empty; str() gives
  // back the same text.
  auto p = parse_proposition("Motion(wubble,)");
  ASSERT_TRUE(p.ok()) << p.error().describe();
  EXPECT_EQ(p->relation, "Motion");
  EXPECT_EQ(p->args, (std::vector<std::string>{"wubble", ""}));
  EXPECT_EQ(p->str(), "Motion(wubble,)");

  auto lead = parse_proposition("R(,x)");
  ASSERT_TRUE(lead.ok());
  EXPECT_EQ(lead->args, (std::vector<std::string>{"", "x"}));
}

TEST(Proposition, NoArguments) {
  auto p = parse_proposition("Jump()");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->relation, "Jump");
  EXPECT_TRUE(p->args.empty());
  EXPECT_EQ(p->str(), "Jump()");
}

TEST(Proposition, OneArgument) {
  auto p = parse_proposition("Moving(r2)");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->args, (std::vector<std::string>{"r2"}));
}

TEST(Proposition, RejectsOtherShapes) {
  // Kerr's handwriting symbols such as "(x 3)" are not Rel(args): opaque.
  for (const char* text : {"(x 3)", "", "NoParens", "Rel(a", "Rel(a)b", "Rel(a)(b)", "Rel((a))",
                           "Re l(a)", "Re,l(a)", "(a)"}) {
    auto p = parse_proposition(text);
    if (p.ok()) {
      ADD_FAILURE() << "'" << text << "' parsed as " << p->str();
    } else {
      EXPECT_FALSE(p.error().message.empty());
    }
  }
  auto empty_rel = parse_proposition("(a,b)");
  ASSERT_FALSE(empty_rel.ok());
  EXPECT_THAT(empty_rel.error().message, HasSubstr("empty relation"));
  auto missing = parse_proposition("Rel(a,b");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("')'"));
}

TEST(SymbolTable, InternsDenseIdsInOrderOfFirstAppearance) {
  SymbolTable t;
  EXPECT_EQ(t.intern("B(x)"), 0u);
  EXPECT_EQ(t.intern("A(x)"), 1u);
  EXPECT_EQ(t.intern("B(x)"), 0u);  // again: the same id
  EXPECT_EQ(t.size(), 2u);
  EXPECT_EQ(t.name(1), "A(x)");
  EXPECT_EQ(t.find("A(x)"), std::optional<PropId>(1));
  EXPECT_EQ(t.find("C(x)"), std::nullopt);
  // Ordered by name, not by id: "A(x)" < "B(x)" although its id is larger.
  EXPECT_TRUE(t.name_less(1, 0));
  EXPECT_FALSE(t.name_less(0, 1));
  EXPECT_FALSE(t.name_less(0, 0));
}

const RoleBinding kBinding = {{"agent", "person"}, {"place", "home"}};

TEST(Roles, LiftReplacesBoundObjectsByRoles) {
  EXPECT_EQ(lift_proposition("Collision(person,home)", kBinding), "Collision(agent,place)");
  // Unbound objects stay; empty arguments stay.
  EXPECT_EQ(lift_proposition("LeftOf(person,box)", kBinding), "LeftOf(agent,box)");
  EXPECT_EQ(lift_proposition("Motion(person,)", kBinding), "Motion(agent,)");
  // Only arguments are renamed, never the relation.
  EXPECT_EQ(lift_proposition("person(person)", kBinding), "person(agent)");
  // Whole arguments only: "personal" is not "person".
  EXPECT_EQ(lift_proposition("Near(personal,home)", kBinding), "Near(personal,place)");
  // Opaque propositions are returned unchanged.
  EXPECT_EQ(lift_proposition("(x 3)", kBinding), "(x 3)");
  EXPECT_EQ(lift_proposition("person", kBinding), "person");
}

TEST(Roles, GroundIsTheReverse) {
  EXPECT_EQ(ground_proposition("Collision(agent,place)", kBinding), "Collision(person,home)");
  EXPECT_EQ(ground_proposition("InFrontOf(agent,wall)", kBinding), "InFrontOf(person,wall)");
  EXPECT_EQ(ground_proposition("(x 3)", kBinding), "(x 3)");
  for (const char* text : {"Collision(person,home)", "Motion(person,)", "R(home,person,box)"}) {
    EXPECT_EQ(ground_proposition(lift_proposition(text, kBinding), kBinding), text);
  }
}

TEST(Roles, RenamingIsSimultaneous) {
  // A binding that swaps names: role "a" is object "b" and role "b" is
  // object "a". Lifting R(a,b): a is object of role b -> b; b -> a. Each
  // argument is renamed once, never twice.
  const RoleBinding swap = {{"a", "b"}, {"b", "a"}};
  ASSERT_TRUE(validate_binding(swap).ok());
  EXPECT_EQ(lift_proposition("R(a,b)", swap), "R(b,a)");
  EXPECT_EQ(ground_proposition("R(a,b)", swap), "R(b,a)");
}

TEST(Roles, ValidateBinding) {
  EXPECT_TRUE(validate_binding(kBinding).ok());
  EXPECT_TRUE(validate_binding({}).ok());

  auto empty_role = validate_binding({{"agent", "person"}, {"", "home"}});
  ASSERT_FALSE(empty_role.ok());
  EXPECT_THAT(empty_role.error().message, HasSubstr("empty role"));
  EXPECT_EQ(empty_role.error().where, "binding[1]");

  auto empty_object = validate_binding({{"agent", ""}});
  ASSERT_FALSE(empty_object.ok());
  EXPECT_THAT(empty_object.error().message, HasSubstr("agent"));

  auto twice = validate_binding({{"agent", "person"}, {"agent", "robot"}});
  ASSERT_FALSE(twice.ok());
  EXPECT_THAT(twice.error().message, HasSubstr("bound twice"));

  auto shared = validate_binding({{"agent", "person"}, {"leader", "person"}});
  ASSERT_FALSE(shared.ok());
  EXPECT_THAT(shared.error().message, HasSubstr("'person'"));
  EXPECT_THAT(shared.error().message, HasSubstr("'agent'"));
  EXPECT_THAT(shared.error().message, HasSubstr("'leader'"));
}

TEST(RoleCheck, NamesTheFirstRoleTheVerbDoesNotHaveAndListsItsRoles) {
  EXPECT_TRUE(check_roles_of("go", {"agent", "place"}, {{"agent", "r2"}, {"place", "dock"}}).ok());
  EXPECT_TRUE(check_roles_of("go", {"agent", "place"}, {}).ok());
  const auto s = check_roles_of("go", {"agent", "place"}, {{"agent", "r2"}, {"leader", "x"}, {"enemy", "y"}});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalid);
  EXPECT_EQ(s.error().where, "binding.leader");
  EXPECT_EQ(s.error().message, "'leader' is not a role of verb 'go' (roles: agent, place)");
}

}  // namespace
}  // namespace verbd

namespace verbd {
namespace {

TEST(Proposition, RandomTextNeverCrashesAndRoundTrips) {
  // Whatever parses prints back to the same text; lifting with an empty
  // binding is the identity.
  std::uint64_t x = 5;
  auto next = [&] { return (x = x * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
  const std::string alphabet = "Ra(),, )(b";
  for (int rep = 0; rep < 20000; ++rep) {
    std::string text;
    for (std::size_t i = 0, n = next() % 12; i < n; ++i) text += alphabet[next() % alphabet.size()];
    auto p = parse_proposition(text);
    if (p.ok()) {
      EXPECT_EQ(p->str(), text);
      EXPECT_FALSE(p->relation.empty());
    }
    EXPECT_EQ(lift_proposition(text, {}), text);
    EXPECT_EQ(ground_proposition(text, {{"a", "b"}}),
              p.ok() ? ground_proposition(p->str(), {{"a", "b"}}) : text);
  }
}

}  // namespace
}  // namespace verbd
