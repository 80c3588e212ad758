// Binding search: the candidate role bindings of a trace, with its limit.
#include "core/recognize/binding_search.h"

#include <gtest/gtest.h>

#include "core/recognize/recognizer.h"
#include "support/states.h"

namespace verbd {
namespace {

TEST(BindingSearch, BindingSearchEnumeratesInjectiveAssignments) {
  auto b = candidate_bindings({"agent", "place"}, {"a", "b", "c"});
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(b->size(), 6u);  // 3·2
  EXPECT_EQ((*b)[0], (RoleBinding{{"agent", "a"}, {"place", "b"}}));
  EXPECT_EQ((*b)[5], (RoleBinding{{"agent", "c"}, {"place", "b"}}));
  auto too_many = candidate_bindings({"r1", "r2", "r3"}, {"a", "b", "c", "d", "e"}, 10);
  ASSERT_FALSE(too_many.ok());  // 60 > 10
  EXPECT_NE(too_many.error().message.find("60"), std::string::npos);
  EXPECT_FALSE(candidate_bindings({"r1", "r2"}, {"a"}).ok());
}

TEST(BindingSearch, WhoDidItFindsTheBinding) {
  SymbolTable symbols;
  auto S = [&](std::initializer_list<const char*> names) { return testing::state_of(symbols, names); };
  // A model lifted to roles: Near(agent,place) then At(agent,place).
  const Vfsm pos = Vfsm::from_paths({{S({"Near(agent,place)"}), S({"At(agent,place)"})}});
  const Pmts trace = {S({"Near(r2,dock)", "Near(dock,r2)"}), S({"At(r2,dock)"})};
  std::set<std::string> object_set;
  add_objects({"Near(r2,dock)", "Near(dock,r2)", "At(r2,dock)"}, object_set);
  const std::vector<std::string> objects(object_set.begin(), object_set.end());
  EXPECT_EQ(objects, (std::vector<std::string>{"dock", "r2"}));
  int hits = 0;
  const auto bindings = candidate_bindings({"agent", "place"}, objects);
  ASSERT_TRUE(bindings.ok());
  for (const auto& binding : *bindings) {
    const auto r = recognize(lift_trace(trace, binding, symbols), pos, nullptr);
    if (!r.occurrences.empty()) {
      ++hits;
      EXPECT_EQ(binding, (RoleBinding{{"agent", "r2"}, {"place", "dock"}}));
    }
  }
  EXPECT_EQ(hits, 1);
}

TEST(BindingSearch, ObjectsAreTheArgumentsOfPropositions) {
  std::set<std::string> objects{"kept"};
  add_objects({"Collision(a,b)", "Motion(c,)", "(x 3)", "Alone"}, objects);
  EXPECT_EQ(objects, (std::set<std::string>{"", "a", "b", "c", "kept"}));
}

TEST(BindingSearch, AGivenRoleStaysAndTheOthersTakeTheRemainingObjects) {
  const std::vector<VerbRoles> verbs = {{"go", {"agent", "place"}}, {"meet", {"agent", "other", "place"}}};
  auto r = search_bindings(verbs, {{"place", "home"}}, {"home", "r1", "r2"}, kMaxBindings, "the search tries");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  ASSERT_EQ(r->size(), 2u);
  // Role order, the given role in its place.
  EXPECT_EQ((*r)[0], (std::vector<RoleBinding>{{{"agent", "r1"}, {"place", "home"}},
                                               {{"agent", "r2"}, {"place", "home"}}}));
  EXPECT_EQ((*r)[1].size(), 2u);
  EXPECT_EQ((*r)[1][0], (RoleBinding{{"agent", "r1"}, {"other", "r2"}, {"place", "home"}}));
}

TEST(BindingSearch, AVerbWithMoreOpenRolesThanFreeObjectsCannotBeBoundYet) {
  auto r = search_bindings({{"meet", {"agent", "other", "place"}}}, {}, {"a", "b"}, kMaxBindings, "x");
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 1u);
  EXPECT_TRUE((*r)[0].empty());
}

TEST(BindingSearch, TooManyBindingsAreAnErrorAtBinding) {
  std::set<std::string> objects;
  for (int i = 0; i < 20; ++i) objects.insert("o" + std::to_string(i));
  // One verb alone: 20·19·18 assignments.
  auto one = search_bindings({{"meet", {"agent", "other", "place"}}}, {}, objects, 1000, "x");
  ASSERT_FALSE(one.ok());
  EXPECT_EQ(one.error().where, "binding");
  EXPECT_EQ(one.error().message.rfind("verb 'meet': ", 0), 0u) << one.error().message;
  // Each verb within the limit, together over it: the subject says who.
  auto both = search_bindings({{"go", {"agent", "place"}}, {"go2", {"agent", "place"}}}, {}, objects, 500,
                              "the stream's objects allow");
  ASSERT_FALSE(both.ok());
  EXPECT_EQ(both.error().where, "binding");
  EXPECT_EQ(both.error().message,
            "the stream's objects allow more than 500 (verb, binding) pairs: give a binding for some roles, or "
            "fewer verbs");
}

}  // namespace
}  // namespace verbd
