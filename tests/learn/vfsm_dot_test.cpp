// The one DOT writer: node shapes, clusters, and escaping of every text that
// comes from outside (quotes, backslashes, line breaks, '&', control
// characters, non-ASCII).
#include "core/learn/vfsm_dot.h"

#include <gtest/gtest.h>

#include "support/states.h"

namespace verbd {
namespace {

class VfsmDotTest : public ::testing::Test {
 protected:
  State S(std::initializer_list<const char*> names) { return testing::state_of(symbols, names); }
  SymbolTable symbols;
};

TEST(DotEscape, QuotesBackslashesLineBreaksAndEntities) {
  EXPECT_EQ(dot_escape("plain(a,b)"), "plain(a,b)");
  EXPECT_EQ(dot_escape("say \"hi\""), "say \\\"hi\\\"");
  EXPECT_EQ(dot_escape("a\\b"), "a\\\\b");
  // A trailing backslash must not escape the closing quote.
  EXPECT_EQ(dot_escape("end\\"), "end\\\\");
  EXPECT_EQ(dot_escape("two\nlines"), "two\\nlines");
  EXPECT_EQ(dot_escape("a&b"), "a&amp;b");
  EXPECT_EQ(dot_escape("tab\there\r\x01\x7f"), "tabhere");
  EXPECT_EQ(dot_escape(""), "");
}

TEST(DotEscape, NonAsciiPassesUnchanged) {
  EXPECT_EQ(dot_escape("Überholen(Straße,é)"), "Überholen(Straße,é)");
  EXPECT_EQ(dot_escape("走(人,地方)"), "走(人,地方)");
}

TEST_F(VfsmDotTest, OneMachineMarksStartAndTerminalsAndEscapesLabels) {
  const Vfsm m = Vfsm::from_paths({{S({"Say(\"hi\")", "B"})}});
  const std::string dot = vfsm_dot(m, symbols, "go", "green");
  EXPECT_EQ(dot.rfind("digraph \"go\" {\n", 0), 0u);
  EXPECT_NE(dot.find("n0 [shape=circle, style=bold, label=\"start\"]"), std::string::npos);
  EXPECT_NE(dot.find("n1 [shape=doublecircle, color=\"green\""), std::string::npos);
  // The label's literals sorted, one a line.
  EXPECT_NE(dot.find("n0 -> n1 [label=\"B\\nSay(\\\"hi\\\")\"]"), std::string::npos);
  EXPECT_EQ(dot.substr(dot.size() - 2), "}\n");
}

TEST_F(VfsmDotTest, PairHasTwoClustersColouredByMachine) {
  const Vfsm pos = Vfsm::from_paths({{S({"Collision(agent,place)"})}});
  const Vfsm neg = Vfsm::from_paths({{S({"Collision(agent,enemy)"})}});
  const std::string dot = vfsm_pair_dot("say \"x\"\\", pos, neg, symbols);
  EXPECT_EQ(dot.rfind("digraph \"say \\\"x\\\"\\\\\" {", 0), 0u);
  EXPECT_NE(dot.find("subgraph \"cluster_p\""), std::string::npos);
  EXPECT_NE(dot.find("subgraph \"cluster_n\""), std::string::npos);
  EXPECT_NE(dot.find("label=\"say \\\"x\\\"\\\\: positive\""), std::string::npos);
  EXPECT_NE(dot.find("p1 [shape=doublecircle, color=\"green\""), std::string::npos);
  EXPECT_NE(dot.find("n1 [shape=doublecircle, color=\"red\""), std::string::npos);
  EXPECT_NE(dot.find("p0 -> p1 [label=\"Collision(agent,place)\"]"), std::string::npos);
  EXPECT_NE(dot.find("n0 -> n1 [label=\"Collision(agent,enemy)\"]"), std::string::npos);
}

TEST_F(VfsmDotTest, NegatedLiteralsAreWrittenAsTheyRead) {
  const Vfsm m = Vfsm::from_paths({{State({symbols.intern("A"), negated(symbols.intern("B"))})}});
  const std::string dot = vfsm_dot(m, symbols, "v", "green");
  EXPECT_NE(dot.find("[label=\"!B\\nA\"]"), std::string::npos) << dot;
}

}  // namespace
}  // namespace verbd
