// Allen relations, canonical pair order, the window and the token order.
#include "core/qual/allen.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

namespace verbd {
namespace {

using R = AllenRelation;

// A table whose ids run against the names: "Z" gets id 0, "A" id 25, so an
// order by id and an order by name disagree.
class AllenTest : public ::testing::Test {
 protected:
  AllenTest() {
    for (char c = 'Z'; c >= 'A'; --c) symbols.intern(std::string(1, c));
  }
  PropId id(char c) const { return *symbols.find(std::string(1, c)); }
  Fluent f(char c, std::int32_t s, std::int32_t e) const { return {id(c), s, e}; }
  std::string token(TokenKey k) const { return AllenToken::from_key(k).str(symbols); }
  std::vector<std::string> tokens(const QualitativeSequence& q) const {
    std::vector<std::string> out;
    for (TokenKey k : q.tokens) out.push_back(token(k));
    return out;
  }
  QualitativeSequence seq(const std::vector<Fluent>& fl, std::int32_t window = 5) const {
    return make_sequence(fl, symbols, SequenceOptions{window});
  }
  SymbolTable symbols;
};

TEST_F(AllenTest, Names) {
  const std::vector<std::string> names = {"equals", "starts-with", "during",       "before",
                                          "meets",  "overlaps",    "finishes-with"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto r = static_cast<R>(i);
    EXPECT_EQ(allen_name(r), names[i]);
    EXPECT_EQ(parse_allen(names[i]), std::optional<R>(r));
  }
  EXPECT_EQ(parse_allen("after"), std::nullopt);
  EXPECT_EQ(parse_allen(""), std::nullopt);
  EXPECT_EQ(parse_allen("Equals"), std::nullopt);
}

TEST_F(AllenTest, EachRelation) {
  // Each pair (a, b) below is canonical (a ends no later than b).
  struct Case {
    Fluent a, b;
    R rel;
  };
  const std::vector<Case> cases = {
      {f('A', 2, 5), f('B', 2, 5), R::kEquals},        // same start, same end
      {f('A', 2, 4), f('B', 2, 6), R::kStartsWith},    // same start, a ends first
      {f('A', 3, 5), f('B', 2, 6), R::kDuring},        // strictly inside
      {f('A', 0, 2), f('B', 3, 5), R::kBefore},        // gap of 1
      {f('A', 0, 2), f('B', 2, 5), R::kMeets},         // gap of 0
      {f('A', 0, 3), f('B', 2, 5), R::kOverlaps},      // a starts first, ends inside b
      {f('A', 0, 5), f('B', 2, 5), R::kFinishesWith},  // same end, a starts first
      // Boundary cases.
      {f('A', 0, 3), f('B', 2, 3), R::kFinishesWith},  // b one step, at a's end
      {f('A', 2, 3), f('B', 2, 9), R::kStartsWith},    // a one step, at b's start
      {f('A', 3, 4), f('B', 2, 9), R::kDuring},        // one step inside
      {f('A', 0, 3), f('B', 2, 4), R::kOverlaps},      // overlap of one step
      {f('A', 0, 1), f('B', 100, 101), R::kBefore},    // a long gap is still before
  };
  for (const auto& c : cases) {
    ASSERT_TRUE(canonical_order(c.a, c.b, symbols));
    EXPECT_EQ(allen_relation(c.a, c.b), c.rel)
        << "[" << c.a.start << "," << c.a.end << ") [" << c.b.start << "," << c.b.end << ")";
  }
}

TEST_F(AllenTest, CanonicalOrder) {
  // a ends first.
  EXPECT_TRUE(canonical_order(f('B', 0, 3), f('A', 0, 4), symbols));
  EXPECT_FALSE(canonical_order(f('A', 0, 4), f('B', 0, 3), symbols));
  // Equal ends: the earlier start first, whatever the names.
  EXPECT_TRUE(canonical_order(f('B', 1, 4), f('A', 2, 4), symbols));
  EXPECT_FALSE(canonical_order(f('A', 2, 4), f('B', 1, 4), symbols));
  // Equal ends and starts: the smaller name first (A < B although A's id is
  // the larger).
  ASSERT_GT(id('A'), id('B'));
  EXPECT_TRUE(canonical_order(f('A', 1, 4), f('B', 1, 4), symbols));
  EXPECT_FALSE(canonical_order(f('B', 1, 4), f('A', 1, 4), symbols));
  // Identical fluents: either order is canonical.
  EXPECT_TRUE(canonical_order(f('A', 1, 4), f('A', 1, 4), symbols));
}

TEST_F(AllenTest, TokenKeyAndText) {
  const AllenToken t{id('A'), R::kOverlaps, id('Q')};
  EXPECT_EQ(AllenToken::from_key(t.key()), t);
  EXPECT_EQ(t.str(symbols), "(A overlaps Q)");
  // The largest ids fit: 30 bits each.
  const AllenToken big{(1u << 30) - 1, R::kFinishesWith, (1u << 30) - 2};
  EXPECT_EQ(AllenToken::from_key(big.key()), big);
  EXPECT_NE(AllenToken({1, R::kBefore, 2}).key(), AllenToken({2, R::kBefore, 1}).key());
}

TEST_F(AllenTest, ParseToken) {
  SymbolTable t;
  auto a = parse_token("(Collision(a,b) before Motion(a,))", t);
  ASSERT_TRUE(a.ok()) << a.error().describe();
  EXPECT_EQ(t.name(a->first), "Collision(a,b)");
  EXPECT_EQ(a->rel, R::kBefore);
  EXPECT_EQ(t.name(a->second), "Motion(a,)");
  EXPECT_EQ(a->str(t), "(Collision(a,b) before Motion(a,))");
  // Kerr's handwriting symbols contain spaces inside parentheses.
  auto h = parse_token("((x 3) finishes-with (y 4))", t);
  ASSERT_TRUE(h.ok()) << h.error().describe();
  EXPECT_EQ(t.name(h->first), "(x 3)");
  EXPECT_EQ(h->rel, R::kFinishesWith);
  EXPECT_EQ(t.name(h->second), "(y 4)");
  // Every relation parses back from str().
  for (int r = 0; r < 7; ++r) {
    const AllenToken tok{id('C'), static_cast<R>(r), id('D')};
    auto back = parse_token(tok.str(symbols), symbols);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, tok);
  }
  for (const char* bad :
       {"", "()", "A before B", "(A after B)", "(before B)", "(A before )", "(A before B", "x"}) {
    EXPECT_FALSE(parse_token(bad, t).ok()) << bad;
  }
}

TEST_F(AllenTest, SequenceUsesCanonicalOrderWhateverTheInputOrder) {
  // B=[2,6) given before A=[0,3): A ends first -> (A overlaps B); sources
  // name A's index (1) first.
  auto q = seq({f('B', 2, 6), f('A', 0, 3)});
  EXPECT_EQ(tokens(q), (std::vector<std::string>{"(A overlaps B)"}));
  ASSERT_EQ(q.sources.size(), 1u);
  EXPECT_EQ(q.sources[0], (std::pair<std::uint32_t, std::uint32_t>{1, 0}));
  // Same interval: by name, "(A equals B)", never "(B equals A)".
  EXPECT_EQ(tokens(seq({f('B', 1, 4), f('A', 1, 4)})), (std::vector<std::string>{"(A equals B)"}));
  // Same end: earlier start first, so "(B finishes-with A)" and no
  // inverse "(A finished-by B)".
  EXPECT_EQ(tokens(seq({f('A', 2, 4), f('B', 1, 4)})),
            (std::vector<std::string>{"(B finishes-with A)"}));
  // a inside b ending earlier: "(A during B)".
  EXPECT_EQ(tokens(seq({f('B', 0, 9), f('A', 3, 5)})), (std::vector<std::string>{"(A during B)"}));
  // Same start: the shorter first.
  EXPECT_EQ(tokens(seq({f('A', 0, 9), f('B', 0, 5)})),
            (std::vector<std::string>{"(B starts-with A)"}));
}

TEST_F(AllenTest, MeetsVersusBefore) {
  // Zero gap is meets, a gap of one is before.
  EXPECT_EQ(tokens(seq({f('A', 0, 2), f('B', 2, 4)})), (std::vector<std::string>{"(A meets B)"}));
  EXPECT_EQ(tokens(seq({f('A', 0, 2), f('B', 3, 4)})), (std::vector<std::string>{"(A before B)"}));
}

TEST_F(AllenTest, Window) {
  // Default window 5: related only when b.start - a.end < 5.
  EXPECT_EQ(tokens(seq({f('A', 0, 2), f('B', 6, 8)})), (std::vector<std::string>{"(A before B)"}));
  EXPECT_TRUE(seq({f('A', 0, 2), f('B', 7, 9)}).empty());  // gap 5 == window: excluded
  EXPECT_TRUE(seq({f('A', 0, 2), f('B', 50, 51)}).empty());
  EXPECT_EQ(SequenceOptions{}.window, 5);
  // Window 0: unlimited.
  EXPECT_EQ(tokens(seq({f('A', 0, 2), f('B', 1000, 1001)}, 0)),
            (std::vector<std::string>{"(A before B)"}));
  // Window 1: meets (gap 0) related, before (gap >= 1) never.
  EXPECT_EQ(tokens(seq({f('A', 0, 2), f('B', 2, 3)}, 1)),
            (std::vector<std::string>{"(A meets B)"}));
  EXPECT_TRUE(seq({f('A', 0, 2), f('B', 3, 4)}, 1).empty());
  // Overlapping pairs (negative gap) are always related.
  EXPECT_EQ(tokens(seq({f('A', 0, 100), f('B', 1, 200)}, 1)),
            (std::vector<std::string>{"(A overlaps B)"}));
  // Window 2: gap 1 in, gap 2 out.
  EXPECT_EQ(seq({f('A', 0, 2), f('B', 3, 4)}, 2).size(), 1u);
  EXPECT_EQ(seq({f('A', 0, 2), f('B', 4, 5)}, 2).size(), 0u);
  // The window is measured from the canonical a's end, whatever the input
  // order: B=[7,9) listed first, A=[0,2) ends first; gap 5 -> excluded.
  EXPECT_TRUE(seq({f('B', 7, 9), f('A', 0, 2)}).empty());
}

TEST_F(AllenTest, TwoIntervalsOfOneProposition) {
  // P on [0,2) and again on [4,6): (P before P); on [0,2) and [2,3): meets.
  EXPECT_EQ(tokens(seq({f('P', 0, 2), f('P', 4, 6)})), (std::vector<std::string>{"(P before P)"}));
  EXPECT_EQ(tokens(seq({f('P', 2, 3), f('P', 0, 2)})), (std::vector<std::string>{"(P meets P)"}));
  // Too far apart for the window.
  EXPECT_TRUE(seq({f('P', 0, 2), f('P', 9, 10)}).empty());
  // A single fluent has no pair.
  EXPECT_TRUE(seq({f('P', 0, 2)}).empty());
  EXPECT_TRUE(seq({}).empty());
}

TEST_F(AllenTest, OrderByMaxEndThenMinStart) {
  // X=[0,4), Y=[2,6), Z=[5,7):
  //   X,Y: overlaps, max end 6
  //   X,Z: before (gap 1), max end 7, min start 0
  //   Y,Z: overlaps, max end 7, min start 2
  auto q = seq({f('Z', 5, 7), f('Y', 2, 6), f('X', 0, 4)});
  EXPECT_EQ(tokens(q),
            (std::vector<std::string>{"(X overlaps Y)", "(X before Z)", "(Y overlaps Z)"}));
  // Sources: indices into the input (Z=0, Y=1, X=2), a first.
  EXPECT_EQ(q.sources,
            (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{2, 1}, {2, 0}, {1, 0}}));
}

TEST_F(AllenTest, OrderThenByAEnd) {
  // A=[0,2), B=[0,3), C=[5,8):
  //   A,B: starts-with, max end 3
  //   A,C: before, max end 8, min start 0, a.end 2
  //   B,C: before, max end 8, min start 0, a.end 3
  EXPECT_EQ(tokens(seq({f('C', 5, 8), f('B', 0, 3), f('A', 0, 2)})),
            (std::vector<std::string>{"(A starts-with B)", "(A before C)", "(B before C)"}));
}

TEST_F(AllenTest, OrderThenByBStart) {
  // A=[0,2), C=[3,8), D=[4,8):
  //   A,C: before, max end 8, min start 0, a.end 2, b.start 3
  //   A,D: before, max end 8, min start 0, a.end 2, b.start 4
  //   C,D: same end, C starts first: finishes-with, min start 3
  EXPECT_EQ(tokens(seq({f('D', 4, 8), f('C', 3, 8), f('A', 0, 2)})),
            (std::vector<std::string>{"(A before C)", "(A before D)", "(C finishes-with D)"}));
}

TEST_F(AllenTest, OrderThenByNames) {
  // P=[0,2), Q=[0,2), R=[3,5): (P equals Q) ends first; (P before R) and
  // (Q before R) tie on every number and go by p's name. Ids run against
  // names, so this is not an order by id.
  EXPECT_EQ(tokens(seq({f('R', 3, 5), f('Q', 0, 2), f('P', 0, 2)})),
            (std::vector<std::string>{"(P equals Q)", "(P before R)", "(Q before R)"}));
  // P=[0,2), R=[3,5), S=[3,5): (P before R), (P before S) tie up to q's
  // name; (R equals S) has min start 3.
  EXPECT_EQ(tokens(seq({f('S', 3, 5), f('R', 3, 5), f('P', 0, 2)})),
            (std::vector<std::string>{"(P before R)", "(P before S)", "(R equals S)"}));
}

TEST_F(AllenTest, SequenceDoesNotDependOnInputOrder) {
  std::vector<Fluent> fl = {f('A', 0, 4), f('B', 2, 6), f('C', 5, 7),  f('A', 6, 9),
                            f('D', 0, 9), f('E', 3, 3), f('B', 8, 12), f('C', 2, 4)};
  const auto ref = seq(fl).tokens;
  // n fluents give at most n(n-1)/2 tokens.
  EXPECT_LE(ref.size(), fl.size() * (fl.size() - 1) / 2);
  EXPECT_EQ(seq(fl, 0).tokens.size(), fl.size() * (fl.size() - 1) / 2);
  std::sort(fl.begin(), fl.end(), [](const Fluent& x, const Fluent& y) { return x.prop < y.prop; });
  do {
    EXPECT_EQ(seq(fl).tokens, ref);
  } while (std::next_permutation(fl.begin(), fl.begin() + 4,
                                 [](const Fluent& x, const Fluent& y) { return x.prop < y.prop; }));
  std::reverse(fl.begin(), fl.end());
  EXPECT_EQ(seq(fl).tokens, ref);
}

TEST_F(AllenTest, PartnerCapKeepsTheLatestEndingPartners) {
  // D=[0,10) ends last; in end order its predecessors are A=[0,2), B=[1,4),
  // C=[3,8). A cap of 2 keeps D's pairs with B and C, and each earlier
  // fluent's own (fewer) pairs.
  const std::vector<Fluent> fl = {f('A', 0, 2), f('B', 1, 4), f('C', 3, 8), f('D', 0, 10)};
  SequenceOptions capped;
  capped.partners = 2;
  const auto all = tokens(seq(fl));
  const auto two = tokens(make_sequence(fl, symbols, capped));
  EXPECT_EQ(all.size(), 6u);
  EXPECT_EQ(two.size(), 5u);  // A–B, A–C, B–C, B–D, C–D: D loses A
  EXPECT_THAT(two, ::testing::Not(::testing::Contains("(A starts-with D)")));
  EXPECT_THAT(all, ::testing::Contains("(A starts-with D)"));
  for (const auto& t : two) EXPECT_THAT(all, ::testing::Contains(t));
  // The cap applies within the window, and with an unlimited window.
  capped.partners = 1;
  EXPECT_EQ(make_sequence(fl, symbols, capped).size(), 3u);
  capped.window = 0;
  EXPECT_EQ(make_sequence(fl, symbols, capped).size(), 3u);
  EXPECT_EQ(SequenceOptions{}.partners, 0);
}

TEST_F(AllenTest, PartnerCapDoesNotDependOnInputOrder) {
  // Equal ends: which partners the cap keeps is decided by start and name.
  std::vector<Fluent> fl = {f('A', 0, 6), f('B', 2, 6), f('C', 1, 6), f('D', 3, 6),
                            f('E', 0, 9), f('F', 4, 9), f('A', 5, 9)};
  SequenceOptions capped;
  capped.partners = 2;
  const auto ref = make_sequence(fl, symbols, capped).tokens;
  EXPECT_EQ(ref.size(), 2u * fl.size() - 3);  // the first three have 0, 1, 2 earlier partners
  std::sort(fl.begin(), fl.end(), [](const Fluent& x, const Fluent& y) { return x.prop < y.prop; });
  do {
    EXPECT_EQ(make_sequence(fl, symbols, capped).tokens, ref);
  } while (std::next_permutation(fl.begin(), fl.begin() + 5,
                                 [](const Fluent& x, const Fluent& y) { return x.prop < y.prop; }));
}

// The work follows the related pairs, not n^2: 100 000 fluents one after
// another relate only to their neighbour (issue #17: an 8 MB trace of such
// fluents took 47 s of pair comparisons in /v1/classify).
TEST_F(AllenTest, ManyFluentsFarApartAreSequencedInTimeOfTheirPairs) {
  std::vector<Fluent> fl;
  for (int i = 0; i < 100000; ++i) fl.push_back(f(static_cast<char>('A' + i % 26), 5 * i, 5 * i + 1));
  const auto start = std::chrono::steady_clock::now();
  const auto q = seq(fl);
  EXPECT_EQ(q.tokens.size(), fl.size() - 1);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

}  // namespace
}  // namespace verbd
