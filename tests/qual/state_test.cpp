// States, PMTS collapsing, and fluent extraction both ways.
#include "core/qual/state.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/qual/fluent.h"

namespace verbd {
namespace {

using ::testing::HasSubstr;

TEST(State, SortsAndRemovesDuplicates) {
  State s({3, 1, 3, 2});
  EXPECT_EQ(s.props(), (std::vector<PropId>{1, 2, 3}));
  EXPECT_EQ(s.size(), 3u);
  EXPECT_FALSE(s.empty());
  EXPECT_TRUE(s.contains(2));
  EXPECT_FALSE(s.contains(0));
  EXPECT_FALSE(s.contains(4));
  EXPECT_TRUE(State().empty());
  EXPECT_EQ(State({2, 1}), State({1, 2, 2}));
  EXPECT_NE(State({1}), State({1, 2}));
}

TEST(State, Superset) {
  const State s({1, 2, 3});
  EXPECT_TRUE(s.is_superset_of(State({1, 3})));
  EXPECT_TRUE(s.is_superset_of(s));
  EXPECT_TRUE(s.is_superset_of(State()));
  EXPECT_FALSE(s.is_superset_of(State({0, 1})));
  EXPECT_FALSE(State().is_superset_of(State({1})));
}

TEST(State, SatisfiesLabelsWithNegatedLiterals) {
  // Label {1, !3}: 1 must hold, 3 must not.
  const State label({1, negated(3)});
  EXPECT_TRUE(State({1}).satisfies(label));
  EXPECT_TRUE(State({1, 2}).satisfies(label));
  EXPECT_FALSE(State({1, 3}).satisfies(label));
  EXPECT_FALSE(State({2}).satisfies(label));
  // Without negated literals, satisfies is the superset test.
  EXPECT_TRUE(State({1, 2}).satisfies(State({2})));
  EXPECT_TRUE(State().satisfies(State()));
  EXPECT_TRUE(State().satisfies(State({negated(4)})));
  // Negated literals sort after every proposition.
  EXPECT_EQ(label.props().back(), negated(3));
  EXPECT_TRUE(is_negated(negated(0)));
  EXPECT_FALSE(is_negated(SymbolTable::kMaxSymbols - 1));
  EXPECT_EQ(proposition_of(negated(7)), 7u);
}

TEST(State, LiteralNamesRoundTrip) {
  SymbolTable symbols;
  const PropId p = symbols.intern("Collision(agent,place)");
  EXPECT_EQ(literal_name(symbols, p), "Collision(agent,place)");
  EXPECT_EQ(literal_name(symbols, negated(p)), "!Collision(agent,place)");
  EXPECT_EQ(intern_literal(symbols, "!Collision(agent,place)"), negated(p));
  EXPECT_EQ(intern_literal(symbols, "Collision(agent,place)"), p);
  EXPECT_EQ(symbols.size(), 1u);
}

TEST(Collapse, RemovesConsecutiveDuplicatesOnly) {
  const State a({1}), b({1, 2}), e;
  // a a b b b a e e -> a b a e; first steps 0, 2, 5, 6.
  const Pmts trace = {a, a, b, b, b, a, e, e};
  std::vector<std::size_t> first;
  const Pmts out = collapse(trace, &first);
  EXPECT_EQ(out, (Pmts{a, b, a, e}));
  EXPECT_EQ(first, (std::vector<std::size_t>{0, 2, 5, 6}));
  EXPECT_EQ(collapse(trace), out);
}

TEST(Collapse, EdgeCases) {
  std::vector<std::size_t> first = {7, 7};
  EXPECT_TRUE(collapse(Pmts{}, &first).empty());
  EXPECT_TRUE(first.empty());  // cleared
  EXPECT_EQ(collapse(Pmts{State({4})}), Pmts{State({4})});
  // States are sets: {2,1} and {1,2} are identical and collapse.
  EXPECT_EQ(collapse(Pmts{State({2, 1}), State({1, 2})}).size(), 1u);
  // Already collapsed: unchanged.
  const Pmts alt = {State({1}), State(), State({1})};
  EXPECT_EQ(collapse(alt), alt);
}

// t:  0    1      2    3    4      5
//     {0}  {0,1}  {1}  {}   {0,2}  {0,2}
// p0 holds on [0,2) and again on [4,6) (still open at the end: closed at 6),
// p1 on [1,3), p2 on [4,6). Sorted by start, end, prop.
const Pmts kTrace = {State({0}), State({0, 1}), State({1}), State(), State({0, 2}), State({0, 2})};
const std::vector<Fluent> kFluents = {{0, 0, 2}, {1, 1, 3}, {0, 4, 6}, {2, 4, 6}};

TEST(Fluents, FromPmts) {
  EXPECT_EQ(fluents_from_pmts(kTrace), kFluents);
  EXPECT_TRUE(fluents_from_pmts({}).empty());
  EXPECT_TRUE(fluents_from_pmts({State(), State()}).empty());
  // Open from the first step to the end: the whole trace.
  EXPECT_EQ(fluents_from_pmts({State({5}), State({5}), State({5})}),
            (std::vector<Fluent>{{5, 0, 3}}));
}

TEST(Fluents, ToPmts) {
  auto p = pmts_from_fluents(kFluents, 6);
  ASSERT_TRUE(p.ok()) << p.error().describe();
  EXPECT_EQ(*p, kTrace);
  // Order of the fluents does not matter.
  std::vector<Fluent> reversed(kFluents.rbegin(), kFluents.rend());
  EXPECT_EQ(*pmts_from_fluents(reversed, 6), kTrace);
  // A longer length adds empty states at the end.
  auto longer = pmts_from_fluents(kFluents, 8);
  ASSERT_TRUE(longer.ok());
  ASSERT_EQ(longer->size(), 8u);
  EXPECT_TRUE((*longer)[6].empty());
  EXPECT_TRUE((*longer)[7].empty());
  // Overlapping intervals of one proposition: the union [0,5).
  auto un = pmts_from_fluents({{3, 0, 3}, {3, 2, 5}}, 5);
  ASSERT_TRUE(un.ok());
  EXPECT_EQ(fluents_from_pmts(*un), (std::vector<Fluent>{{3, 0, 5}}));
  // An empty interval [2,2) sets nothing.
  auto empty_interval = pmts_from_fluents({{3, 2, 2}}, 3);
  ASSERT_TRUE(empty_interval.ok());
  EXPECT_EQ(*empty_interval, (Pmts{State(), State(), State()}));
  EXPECT_TRUE(pmts_from_fluents({}, 0)->empty());
}

TEST(Fluents, RoundTripOnRandomTraces) {
  // PMTS -> fluents -> PMTS is the identity for any trace.
  std::uint64_t x = 12345;
  auto next = [&] { return (x = x * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
  for (int rep = 0; rep < 50; ++rep) {
    Pmts trace;
    const std::size_t n = next() % 30;
    for (std::size_t t = 0; t < n; ++t) {
      std::vector<PropId> props;
      for (PropId p = 0; p < 5; ++p) {
        if (next() % 2) props.push_back(p);
      }
      trace.emplace_back(props);
    }
    const auto fl = fluents_from_pmts(trace);
    auto back = pmts_from_fluents(fl, static_cast<std::int32_t>(trace.size()));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, trace);
    EXPECT_LE(trace_length(fl), static_cast<std::int32_t>(trace.size()));
  }
}

TEST(Fluents, ToPmtsErrors) {
  // end < start: fluents[1] is [4,3).
  auto bad = pmts_from_fluents({{0, 0, 2}, {1, 4, 3}}, 6);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().where, "fluents[1]");
  EXPECT_THAT(bad.error().message, HasSubstr("before start"));
  // end > length: fluents[2] ends at 7 in a trace of 6 steps.
  auto past = pmts_from_fluents({{0, 0, 2}, {1, 1, 3}, {2, 5, 7}}, 6);
  ASSERT_FALSE(past.ok());
  EXPECT_EQ(past.error().where, "fluents[2]");
  EXPECT_THAT(past.error().message, HasSubstr("length 6"));
  // end == length is fine (half-open).
  EXPECT_TRUE(pmts_from_fluents({{2, 5, 6}}, 6).ok());
  // Negative start.
  auto neg = pmts_from_fluents({{0, -1, 2}}, 6);
  ASSERT_FALSE(neg.ok());
  EXPECT_EQ(neg.error().where, "fluents[0]");
  EXPECT_THAT(neg.error().message, HasSubstr("negative"));
  // Negative length.
  auto len = pmts_from_fluents({}, -1);
  ASSERT_FALSE(len.ok());
  EXPECT_EQ(len.error().where, "length");
}

TEST(Fluents, TraceLengthAndValidate) {
  EXPECT_EQ(trace_length({}), 0);
  EXPECT_EQ(trace_length(kFluents), 6);
  EXPECT_EQ(trace_length({{0, 0, 9}, {1, 3, 4}}), 9);
  EXPECT_TRUE(validate_fluents(kFluents).ok());
  EXPECT_TRUE(validate_fluents({{0, 3, 3}}).ok());
  auto s = validate_fluents({{0, 0, 1}, {0, 0, 1}, {0, 5, 2}});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().where, "fluents[2]");
  EXPECT_EQ(s.error().describe().rfind("fluents[2]: ", 0), 0u);
}

}  // namespace
}  // namespace verbd
