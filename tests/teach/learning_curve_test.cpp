// Trajectory CSVs (written, read back, bad files named) and the learning
// curve's summary statistics.
#include "core/teach/learning_curve.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace verbd {
namespace {

EpisodeRecord episode(std::int32_t e, Label label, std::optional<double> f1, double ms = 10) {
  EpisodeRecord r;
  r.episode = e;
  r.scenario = "go.yaml#" + std::to_string(e);
  r.label = label;
  r.planning_ms = ms;
  if (f1) {
    r.precision = 1.0;
    r.recall = *f1;
    r.f1 = f1;
  }
  return r;
}

TEST(TrajectoryCsv, RoundTripsIncludingEmptyRecognitionColumnsAndQuotedScenarios) {
  std::vector<EpisodeRecord> eps = {episode(0, Label::kNeither, std::nullopt, 12.5),
                                    episode(1, Label::kSuccess, 0.5), episode(2, Label::kViolation, 1.0)};
  eps[2].scenario = "a,b \"c\"";
  const std::string csv = trajectory_csv(eps);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), kTrajectoryCsvHeader);
  EXPECT_NE(csv.find("0,go.yaml#0,neither,12.5,,,\n"), std::string::npos) << csv;
  auto back = parse_trajectory_csv(csv, "t.csv");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  ASSERT_EQ(back->size(), 3u);
  EXPECT_EQ((*back)[0].label, Label::kNeither);
  EXPECT_FALSE((*back)[0].f1.has_value());
  EXPECT_DOUBLE_EQ((*back)[0].planning_ms, 12.5);
  EXPECT_DOUBLE_EQ(*(*back)[1].f1, 0.5);
  EXPECT_EQ((*back)[2].scenario, "a,b \"c\"");
  EXPECT_EQ((*back)[2].label, Label::kViolation);
}

TEST(TrajectoryCsv, BadFilesAreRejectedWithTheLineAndField) {
  const std::string header = std::string(kTrajectoryCsvHeader) + "\n";
  auto e = parse_trajectory_csv("episode,label\n", "t.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().where, "t.csv:1");
  e = parse_trajectory_csv(header + "0,s,won,1,,,\n", "t.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().where, "t.csv:2: label");
  e = parse_trajectory_csv(header + "0,s,success,1,,,\n2,s,success,1,1,1,1\n", "t.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().where, "t.csv:3: episode");
  e = parse_trajectory_csv(header + "0,s,success,1,,,1.5\n", "t.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().where, "t.csv:2: f1");
  e = parse_trajectory_csv(header + "0,s,success,1,,\n", "t.csv");
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("7 fields"), std::string::npos);
  EXPECT_FALSE(parse_trajectory_csv("", "t.csv").ok());
}

TEST(Generalization, RoundTripsAndChecksItsCounts) {
  GeneralizationResult g{4, 3, 1, 0};
  auto back = generalization_from_json(to_json(g));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->success, 3);
  EXPECT_DOUBLE_EQ(back->rate(), 0.75);
  EXPECT_FALSE(generalization_from_json(nlohmann::json{{"scenarios", 4}, {"success", 1}, {"violation", 0}, {"neither", 0}}).ok());
  EXPECT_FALSE(generalization_from_json(nlohmann::json{{"scenarios", -1}}).ok());
}

TEST(CurveSummary, PerEpisodeRatesStandardErrorsAndHeadlines) {
  using verbd::Label;
  // Two trajectories of three episodes.
  const std::vector<std::vector<EpisodeRecord>> t = {
      {episode(0, Label::kNeither, std::nullopt, 10), episode(1, Label::kSuccess, 0.5, 20),
       episode(2, Label::kSuccess, 1.0, 30)},
      {episode(0, Label::kSuccess, std::nullopt, 10), episode(1, Label::kViolation, 1.0, 20),
       episode(2, Label::kSuccess, 1.0, 30)}};
  const CurveSummary s = summarize_curve("go", "sig", t, {GeneralizationResult{2, 2, 0, 0}, GeneralizationResult{2, 1, 1, 0}});
  EXPECT_EQ(s.trajectories, 2);
  ASSERT_EQ(s.per_episode.size(), 3u);
  EXPECT_DOUBLE_EQ(s.per_episode[0].p_success, 0.5);
  EXPECT_DOUBLE_EQ(s.per_episode[0].p_success_se, std::sqrt(0.25 / 2));
  EXPECT_FALSE(s.per_episode[0].f1.has_value());
  EXPECT_DOUBLE_EQ(*s.per_episode[1].f1, 0.75);
  EXPECT_DOUBLE_EQ(*s.per_episode[1].f1_se, 0.25);  // sd 0.3536 / sqrt(2)
  EXPECT_DOUBLE_EQ(s.per_episode[2].p_success, 1.0);
  EXPECT_DOUBLE_EQ(s.per_episode[2].p_success_se, 0.0);
  EXPECT_DOUBLE_EQ(s.final_p_success, 1.0);
  EXPECT_DOUBLE_EQ(s.mean_p_success, 0.75);  // episodes 1 and 2: 0.5, 1.0
  EXPECT_DOUBLE_EQ(*s.final_f1, 1.0);
  EXPECT_DOUBLE_EQ(*s.mean_f1, 0.875);
  EXPECT_DOUBLE_EQ(s.mean_planning_ms, 25.0);  // episodes 1 and 2: 20, 30
  EXPECT_EQ(s.generalization_scenarios, 2);
  EXPECT_DOUBLE_EQ(*s.generalization_rate, 0.75);
  const auto j = to_json(s);
  EXPECT_EQ(j["per_episode"].size(), 3u);
  EXPECT_TRUE(j["per_episode"][0]["f1"].is_null());
  EXPECT_EQ(j["generalization"]["success_rate"], 0.75);
}

TEST(CurveSummary, AModelWithoutRecognitionHasNoF1) {
  const std::vector<std::vector<EpisodeRecord>> t = {
      {episode(0, Label::kNeither, std::nullopt), episode(1, Label::kSuccess, std::nullopt)}};
  const CurveSummary s = summarize_curve("go", "ml", t, {GeneralizationResult{}});
  EXPECT_FALSE(s.final_f1.has_value());
  EXPECT_FALSE(s.mean_f1.has_value());
  EXPECT_FALSE(s.generalization_rate.has_value());
  EXPECT_TRUE(to_json(s)["final_f1"].is_null());
}

}  // namespace
}  // namespace verbd
