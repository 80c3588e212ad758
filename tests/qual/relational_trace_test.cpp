// RelationalTrace and the one fluents ↔ PMTS conversion
// (core/qual/relational_trace.h, core/qual/fluent.h states_of), and the one
// Label (core/qual/label.h).
#include <gtest/gtest.h>

#include "core/qual/fluent.h"
#include "core/qual/label.h"
#include "core/qual/relational_trace.h"

namespace verbd {
namespace {

TEST(RelationalTrace, PmtsOfClipsFluentsToTheTrace) {
  SymbolTable symbols;
  const RelationalTrace t{{{"A()", -1, 2}, {"B()", 1, 9}}, 3};
  const Pmts p = pmts_of(t, symbols);
  ASSERT_EQ(p.size(), 3u);
  const PropId a = *symbols.find("A()"), b = *symbols.find("B()");
  EXPECT_EQ(p[0], State({a}));
  EXPECT_EQ(p[1], State({a, b}));
  EXPECT_EQ(p[2], State({b}));
  EXPECT_TRUE(pmts_of(RelationalTrace{{{"A()", 0, 1}}, -1}, symbols).empty());
}

TEST(RelationalTrace, RelationalOfCollapsesAndRoundTrips) {
  SymbolTable symbols;
  const PropId a = symbols.intern("A()");
  const Pmts p{State({a}), State({a}), State(), State({a})};
  const RelationalTrace r = relational_of(p, symbols);
  EXPECT_EQ(r.length, 3);
  EXPECT_EQ(r.fluents, (std::vector<NamedFluent>{{"A()", 0, 1}, {"A()", 2, 3}}));
  EXPECT_EQ(pmts_of(r, symbols), collapse(p));
}

TEST(RelationalTrace, StatesOfAgreesWithTheCheckingForm) {
  const std::vector<Fluent> fl{{1, 0, 2}, {2, 1, 3}};
  auto checked = pmts_from_fluents(fl, 3);
  ASSERT_TRUE(checked.ok());
  EXPECT_EQ(states_of(fl, 3), *checked);
}

TEST(Label, NamesRoundTrip) {
  for (Label l : {Label::kSuccess, Label::kViolation, Label::kNeither}) {
    EXPECT_EQ(parse_label(label_name(l)), l);
  }
  EXPECT_STREQ(label_name(Label::kViolation), "violation");
  EXPECT_FALSE(parse_label("Success").has_value());
}

}  // namespace
}  // namespace verbd
