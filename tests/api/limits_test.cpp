// The work estimators and limits of api/limits.h and the memory budget of
// api/memory_budget.h: the estimates are exact where they claim to be (Allen
// pairs against sequence_of), the cases are refused naming their
// flag, and the authors' data fits the defaults.
#include "api/limits.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "api/memory_budget.h"
#include "core/qual/lisp_reader.h"

namespace verbd::api {
namespace {

RelationalTrace trace_of(std::vector<NamedFluent> fluents, std::int32_t length) { return {std::move(fluents), length}; }

TEST(AllenPairs, CountsExactlyThePairsTheSequenceRelates) {
  std::mt19937 rng(17);
  for (int round = 0; round < 200; ++round) {
    const int n = 1 + static_cast<int>(rng() % 40);
    std::vector<NamedFluent> fl;
    std::int32_t length = 1;
    for (int i = 0; i < n; ++i) {
      const auto start = static_cast<std::int32_t>(rng() % 30);
      const auto end = start + 1 + static_cast<std::int32_t>(rng() % 10);
      fl.push_back({"P" + std::to_string(i) + "(a)", start, end});
      length = std::max(length, end);
    }
    const auto trace = trace_of(fl, length);
    SymbolTable symbols;
    EXPECT_EQ(allen_pairs(trace, SequenceOptions{}.window), sequence_of(trace, symbols).size()) << "round " << round;
  }
  EXPECT_EQ(allen_pairs(trace_of({{"A", 0, 1}, {"B", 100, 101}, {"C", 0, 200}}, 200), 0), 3u);  // window 0: all
}

TEST(TraceCells, AreTheStepsPlusTheFluentDurations) {
  EXPECT_EQ(trace_cells(trace_of({{"A", 0, 10}, {"B", 5, 6}}, 12)), 12u + 10u + 1u);
  EXPECT_EQ(trace_cells(trace_of({}, 0)), 0u);
}

TEST(CheckTraceWork, OneStateOfTwentyThousandPropositionsNamesMaxAllenPairs) {
  std::vector<NamedFluent> fl;
  for (int i = 0; i < 20000; ++i) fl.push_back({"P" + std::to_string(i) + "(a,b)", 0, 1});
  auto p = check_trace_work(trace_of(fl, 1), WorkLimits{}, "trace");
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->status, 422);
  EXPECT_EQ(p->type, "too-much-work");
  EXPECT_EQ(p->field, "trace");
  EXPECT_NE(p->detail.find("199990000"), std::string::npos) << p->detail;  // 20000 x 19999 / 2
  EXPECT_NE(p->detail.find("--max-allen-pairs"), std::string::npos) << p->detail;
}

TEST(CheckTraceWork, ThousandFluentsOverAMillionStepsNamesMaxTraceCells) {
  std::vector<NamedFluent> fl;
  for (int i = 0; i < 1000; ++i) fl.push_back({"P" + std::to_string(i) + "(a,b)", 0, 1'000'000});
  auto p = check_trace_work(trace_of(fl, 1'000'000), WorkLimits{}, "trace");
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->status, 422);
  EXPECT_NE(p->detail.find("--max-trace-cells"), std::string::npos) << p->detail;
}

TEST(CheckTraceWork, EveryKerrEpisodeFitsTheDefaults) {
  const std::filesystem::path kerr = std::filesystem::path(VERBD_SHARED_DATA) / "kerr";
  if (!std::filesystem::exists(kerr)) GTEST_SKIP() << "no shared data at " << kerr;
  std::size_t episodes = 0;
  for (const auto& f : std::filesystem::recursive_directory_iterator(kerr)) {
    if (f.path().extension() != ".lisp") continue;
    std::ifstream in(f.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    SymbolTable symbols;
    auto parsed = parse_kerr_text(text, f.path().filename().string(), "x", symbols);
    ASSERT_TRUE(parsed) << f.path() << ": " << parsed.error().describe();
    for (const auto& e : *parsed) {
      RelationalTrace t;
      t.length = e.length;
      for (const auto& fl : e.fluents) t.fluents.push_back({symbols.name(fl.prop), fl.start, fl.end});
      auto p = check_trace_work(t, WorkLimits{}, "trace");
      EXPECT_FALSE(p.has_value()) << f.path() << " episode " << e.id << ": " << (p ? p->detail : "");
      ++episodes;
    }
  }
  EXPECT_GT(episodes, 100u);
}

TEST(YamlShape, CountsFlowItemsOutsideQuotesAndComments) {
  EXPECT_EQ(yaml_shape("a: [1, 2, 3]").nodes, 1u + 1u + 1u + 2u);  // the line, ':', '[', two ','
  EXPECT_EQ(yaml_shape("a: \"x, y, z\"").nodes, 2u);
  EXPECT_EQ(yaml_shape("a: b # c, d, e").nodes, 2u);
  // A quote inside a plain scalar hides nothing.
  EXPECT_EQ(yaml_shape("[don't, a, b]").nodes, 1u + 1u + 2u);
  EXPECT_EQ(yaml_shape("- a\n- b\n").nodes, 3u + 2u);
  EXPECT_EQ(yaml_shape("a: [[[{b: c}]]]").flow_depth, 4u);
}

TEST(YamlShape, AFourMegabyteFlowSequenceIsRefusedAndTheTeacherFilesFit) {
  std::string yaml = "start: [";
  while (yaml.size() < (std::size_t{4} << 20)) yaml += "0,";
  yaml += "0]\n";
  auto p = check_yaml_shape(yaml, WorkLimits{});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->status, 422);
  EXPECT_NE(p->detail.find("--max-scenario-nodes"), std::string::npos) << p->detail;
  auto deep = check_yaml_shape("a: " + std::string(65, '[') + std::string(65, ']'), WorkLimits{});
  ASSERT_TRUE(deep.has_value());
  EXPECT_EQ(deep->status, 400);

  const std::filesystem::path teacher = std::filesystem::path(VERBD_SHARED_DATA) / "teacher" / "ww2d";
  if (!std::filesystem::exists(teacher)) GTEST_SKIP() << "no shared data at " << teacher;
  for (const auto& f : std::filesystem::directory_iterator(teacher)) {
    std::ifstream in(f.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_FALSE(check_yaml_shape(text, WorkLimits{}).has_value()) << f.path();
    EXPECT_LT(yaml_shape(text).nodes * 10, WorkLimits{}.max_scenario_nodes) << f.path();
  }
}

TEST(MemoryBudget, ReservesUpToItsCapacityAndGivesBackOnRelease) {
  MemoryBudget budget(100);
  auto a = budget.reserve(60);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(budget.in_use(), 60u);
  EXPECT_FALSE(budget.reserve(41).has_value());  // in flight: 503 + Retry-After
  EXPECT_FALSE(budget.reserve(101).has_value());  // never fits: 413
  {
    auto b = budget.reserve(40);
    ASSERT_TRUE(b.has_value());
    EXPECT_EQ(budget.in_use(), 100u);
  }
  EXPECT_EQ(budget.in_use(), 60u);
  a.reset();
  EXPECT_EQ(budget.in_use(), 0u);
  MemoryBudget unbounded(0);
  EXPECT_TRUE(unbounded.reserve(std::size_t{1} << 60).has_value());
}

}  // namespace
}  // namespace verbd::api

namespace verbd::api {
namespace {

TEST(MemoryBudget, AReservationGrowsWhileTheCapacityAllowsAndKeepsWhatItHeldOtherwise) {
  // A chunked body starts with nothing reserved and grows as it arrives.
  MemoryBudget budget(100);
  auto other = budget.reserve(30);
  auto growing = budget.reserve(0);
  ASSERT_TRUE(other && growing);
  EXPECT_TRUE(growing->grow_to(50));
  EXPECT_EQ(budget.in_use(), 80u);
  EXPECT_TRUE(growing->grow_to(20));  // holds more already
  EXPECT_EQ(growing->bytes(), 50u);
  EXPECT_FALSE(growing->grow_to(71));  // 30 + 71 > 100
  EXPECT_EQ(growing->bytes(), 50u);
  EXPECT_EQ(budget.in_use(), 80u);
  EXPECT_TRUE(growing->grow_to(70));
  growing.reset();
  EXPECT_EQ(budget.in_use(), 30u);
}

}  // namespace
}  // namespace verbd::api
