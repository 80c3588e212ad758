// The learning-curve figure: well-formed XML, the paper's 2 × 5 panels, one
// curve per model and row (none for ml's F1).
#include "core/teach/figure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

namespace verbd {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Checks that every element is closed in order (a minimal XML well-formedness
// check: tags balance, attributes quoted, no stray '<' or '&').
::testing::AssertionResult well_formed(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t i = 0;
  if (xml.rfind("<?xml", 0) == 0) i = xml.find("?>") + 2;
  while (i < xml.size()) {
    const std::size_t lt = xml.find('<', i);
    const std::string text = xml.substr(i, lt == std::string::npos ? std::string::npos : lt - i);
    for (std::size_t a = text.find('&'); a != std::string::npos; a = text.find('&', a + 1)) {
      if (!std::regex_search(text.substr(a), std::regex("^&(amp|lt|gt|quot|apos);"))) {
        return ::testing::AssertionFailure() << "unescaped & in text near " << text.substr(a, 20);
      }
    }
    if (lt == std::string::npos) break;
    const std::size_t gt = xml.find('>', lt);
    if (gt == std::string::npos) return ::testing::AssertionFailure() << "unclosed tag at " << lt;
    const std::string tag = xml.substr(lt + 1, gt - lt - 1);
    if (tag.find('<') != std::string::npos) return ::testing::AssertionFailure() << "'<' inside a tag: " << tag;
    static const std::regex element(R"(^/?[A-Za-z][\w:-]*(\s+[\w:-]+="[^"<]*")*\s*/?$)");
    if (!std::regex_match(tag, element)) return ::testing::AssertionFailure() << "malformed tag: <" << tag << ">";
    const std::string name = tag.substr(tag[0] == '/', tag.find_first_of(" \t\n/", 1) - (tag[0] == '/'));
    if (tag[0] == '/') {
      if (open.empty() || open.back() != name) {
        return ::testing::AssertionFailure() << "</" << name << "> closes " << (open.empty() ? "nothing" : open.back());
      }
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(name);
    }
    i = gt + 1;
  }
  if (!open.empty()) return ::testing::AssertionFailure() << "<" << open.back() << "> never closed";
  return ::testing::AssertionSuccess();
}

CurveSummary curve(const std::string& verb, const std::string& model, bool f1, std::int32_t episodes) {
  CurveSummary c;
  c.verb = verb;
  c.model = model;
  c.trajectories = 15;
  for (std::int32_t e = 0; e < episodes; ++e) {
    CurvePoint p;
    p.episode = e;
    p.n = 15;
    p.p_success = std::min(1.0, 0.1 * e);
    p.p_success_se = std::sqrt(p.p_success * (1 - p.p_success) / 15);
    if (f1 && e > 0) {
      p.f1 = 0.5;
      p.f1_se = 0.1;
    }
    c.per_episode.push_back(p);
  }
  return c;
}

TEST(Figure, TheGridHasTenPanelsAndACurvePerModelAndRow) {
  const std::vector<std::string> verbs = {"go", "go_via", "follow", "intercept", "avoid"};
  const std::vector<std::string> models = {"sig", "core", "ml"};
  std::vector<CurveSummary> curves;
  for (const auto& v : verbs) {
    for (const auto& m : models) curves.push_back(curve(v, m, m != "ml", v == "avoid" ? 25 : 12));
  }
  const std::string svg = learning_curve_svg(curves, verbs, models);
  EXPECT_TRUE(well_formed(svg));
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_EQ(count(svg, "<svg "), 1u);
  EXPECT_EQ(count(svg, "<g class=\"panel\""), 10u);
  // Top row: 5 verbs × 3 models; bottom row: ml has no F1.
  EXPECT_EQ(count(svg, "<polyline class=\"curve\""), 5u * 3 + 5u * 2);
  EXPECT_EQ(count(svg, "data-model=\"ml\""), 5u);
  // Titles, row labels, axis labels and the legend.
  for (const auto& v : verbs) EXPECT_NE(svg.find(">" + v + "</text>"), std::string::npos) << v;
  EXPECT_NE(svg.find(">P(success)</text>"), std::string::npos);
  EXPECT_NE(svg.find(">F1</text>"), std::string::npos);
  EXPECT_NE(svg.find(">episode</text>"), std::string::npos);
  EXPECT_NE(svg.find("<g class=\"legend\">"), std::string::npos);
  for (const auto& m : models) EXPECT_NE(svg.find(">" + m + "</text>"), std::string::npos) << m;
  EXPECT_GT(count(svg, "class=\"errorbar\""), 0u);
  // Episode 0 is not drawn: a 12-episode curve has 11 points.
  const std::size_t first = svg.find("<polyline class=\"curve\"");
  const std::string points = svg.substr(svg.find("points=\"", first) + 8);
  EXPECT_EQ(count(points.substr(0, points.find('"')), ","), 11u);
}

TEST(Figure, MissingCurvesAndEscapedNamesStayWellFormed) {
  const std::string svg = learning_curve_svg({curve("go", "a<b&c", true, 3)}, {"go", "avoid"}, {"a<b&c", "core"});
  EXPECT_TRUE(well_formed(svg));
  EXPECT_EQ(count(svg, "<g class=\"panel\""), 4u);
  EXPECT_EQ(count(svg, "<polyline class=\"curve\""), 2u);
  EXPECT_NE(svg.find("a&lt;b&amp;c"), std::string::npos);
}

}  // namespace
}  // namespace verbd
