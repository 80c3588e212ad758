// Who did it: rival assignments of the same objects are ranked by the
// propositions over the roles their demonstrations never held.
#include "core/recognize/attribution.h"

#include <gtest/gtest.h>

#include <tuple>

#include "support/states.h"

namespace verbd {
namespace {

TEST(Attribution, APropositionOverRolesNoDemonstrationHeldIsUnseen) {
  SymbolTable symbols;
  auto S = [&](std::initializer_list<const char*> names) { return testing::state_of(symbols, names); };
  const Pmts demo = {S({"InFrontOf(agent,place)"}), S({"Collision(agent,place)"})};
  const Vfsm pos = Vfsm::from_paths({{S({"Collision(agent,place)"})}}).with_stage_stats({demo});
  const RoleFit fit({"agent", "place"}, pos, Vfsm(), symbols);
  EXPECT_FALSE(fit.unseen("Collision(agent,place)"));
  EXPECT_TRUE(fit.unseen("InFrontOf(place,agent)"));
  EXPECT_FALSE(fit.unseen("InFrontOf(place,rock)"));  // not over roles alone
  EXPECT_FALSE(fit.unseen("Noise"));
  // Without stage stats every assignment fits equally.
  const RoleFit blind({"agent", "place"}, Vfsm::from_paths({{S({"Collision(agent,place)"})}}), Vfsm(), symbols);
  EXPECT_FALSE(blind.unseen("InFrontOf(place,agent)"));
}

TEST(Attribution, OnlyTheBestFittingRivalsStay) {
  struct Item {
    std::string verb;
    RoleBinding binding;
    std::size_t misfit;
  };
  const std::vector<Item> items = {{"go", {{"agent", "a"}, {"place", "b"}}, 0},
                                   {"go", {{"agent", "b"}, {"place", "a"}}, 1},
                                   {"go", {{"agent", "a"}, {"place", "c"}}, 2}};  // other objects: no rival
  const auto kept = best_fits(
      items.size(), [&](std::size_t i) { return std::make_tuple(items[i].verb, bound_objects(items[i].binding)); },
      [&](std::size_t i) { return items[i].misfit; });
  EXPECT_EQ(kept, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(bound_objects({{"agent", "z"}, {"place", "a"}}), (std::vector<std::string>{"a", "z"}));
}

}  // namespace
}  // namespace verbd
