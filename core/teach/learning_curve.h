// Learning curves of the teaching experiment (teaching.h): a trajectory's
// episodes as CSV (the experiment's per-trajectory file, read back on
// resume), its generalization result as JSON, and the summary over a verb ×
// model's trajectories — per episode P(success) with its binomial standard
// error, mean F1 with its standard error, mean planning time — that
// summary.json and the figure (figure.h) are made of.
//
// Conventions: episode 0 is performed before any demonstration was learned
// (teaching.h) and has no F1; the headline numbers — final, mean over
// episodes — are over episodes 1…N−1, the paper's curve. Pure functions;
// thread-safe.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/qual/result.h"
#include "core/teach/teaching.h"

namespace verbd {

// "episode,scenario,label,planning_ms,precision,recall,f1\n" then one row
// per episode; the recognition columns are empty where there was no test.
inline constexpr std::string_view kTrajectoryCsvHeader = "episode,scenario,label,planning_ms,precision,recall,f1";
std::string trajectory_csv(const std::vector<EpisodeRecord>& episodes);
// Parses trajectory_csv's output; errors name the line and column
// (`where` is the file, for messages).
Result<std::vector<EpisodeRecord>> parse_trajectory_csv(std::string_view text, const std::string& where);

nlohmann::json to_json(const GeneralizationResult& g);
Result<GeneralizationResult> generalization_from_json(const nlohmann::json& j);

struct CurvePoint {
  std::int32_t episode = 0;
  std::int32_t n = 0;              // trajectories with this episode
  double p_success = 0;
  double p_success_se = 0;         // sqrt(p(1−p)/n)
  std::optional<double> f1, f1_se; // mean F1 and its standard error; none without tests
  double planning_ms = 0;          // mean
};

struct CurveSummary {
  std::string verb, model;
  std::int32_t trajectories = 0;
  std::vector<CurvePoint> per_episode;  // episode 0 first
  // Over episodes 1…N−1 (N: the shortest trajectory's episodes).
  double final_p_success = 0, mean_p_success = 0;
  std::optional<double> final_f1, mean_f1;
  double mean_planning_ms = 0;  // over episodes 1…N−1 too (episode 0 plans blind: per_episode[0])
  // §2b: mean over trajectories of the final model's success rate on the
  // generated scenarios, with its standard error; scenarios = per trajectory.
  std::int32_t generalization_scenarios = 0;
  std::optional<double> generalization_rate, generalization_se;
};

// Summarises the trajectories (each its episodes, and its generalization
// result at the same index) of one verb and model.
CurveSummary summarize_curve(const std::string& verb, const std::string& model,
                             const std::vector<std::vector<EpisodeRecord>>& trajectories,
                             const std::vector<GeneralizationResult>& generalization);

nlohmann::json to_json(const CurveSummary& s);

}  // namespace verbd
