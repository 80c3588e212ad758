// The maximum-likelihood baseline of Kollar et al., as the paper compares
// against: a trace's features are, per proposition, the fraction of its steps
// at which the proposition is true; the model is one Gaussian per
// proposition seen in the success traces (mean and variance of that fraction,
// variance floored); a trace's log-likelihood sums, over the model's
// propositions, log max(density, floor).
//
// Immutable after fit(); share between threads freely.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/qual/result.h"
#include "core/qual/state.h"

namespace verbd {

struct MlOptions {
  double variance_floor = 1e-3;     // smallest variance of a fraction
  double probability_floor = 1e-6;  // smallest density counted
};

class MlModel {
 public:
  struct Feature {
    PropId prop = 0;
    double mean = 0;
    double variance = 0;
  };

  MlModel() = default;
  // Fits on success traces (uncollapsed: fractions are of time).
  static MlModel fit(const std::vector<Pmts>& successes, const MlOptions& options = {});

  // Log-likelihood of a whole trace.
  double log_likelihood(const Pmts& trace) const;
  // Of a trace summarised by per-proposition true-step counts over `steps`
  // steps (counts indexed by PropId; missing ids count 0) — what the planner
  // keeps incrementally.
  double log_likelihood(std::span<const std::int32_t> counts, std::int32_t steps) const;

  const std::vector<Feature>& features() const { return features_; }
  std::int32_t traces() const { return traces_; }
  const MlOptions& options() const { return options_; }

  nlohmann::json to_json(const SymbolTable& symbols) const;
  static Result<MlModel> from_json(const nlohmann::json& j, SymbolTable& symbols);

 private:
  double feature_log_density(const Feature& f, double fraction) const;

  std::vector<Feature> features_;  // sorted by prop id
  std::int32_t traces_ = 0;
  MlOptions options_;
};

// Per-proposition true-step counts of a trace (indexed by PropId).
std::vector<std::int32_t> true_step_counts(const Pmts& trace);

}  // namespace verbd
