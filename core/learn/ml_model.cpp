#include "core/learn/ml_model.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/learn/json_integer.h"

namespace verbd {

std::vector<std::int32_t> true_step_counts(const Pmts& trace) {
  std::vector<std::int32_t> counts;
  for (const State& s : trace) {
    for (PropId p : s.props()) {
      if (p >= counts.size()) counts.resize(p + 1, 0);
      ++counts[p];
    }
  }
  return counts;
}

MlModel MlModel::fit(const std::vector<Pmts>& successes, const MlOptions& options) {
  MlModel m;
  m.options_ = options;
  std::vector<std::vector<double>> fractions;  // per trace, indexed by prop
  std::map<PropId, int> seen;
  for (const Pmts& t : successes) {
    if (t.empty()) continue;
    const auto counts = true_step_counts(t);
    std::vector<double> f(counts.size());
    for (std::size_t p = 0; p < counts.size(); ++p) {
      f[p] = static_cast<double>(counts[p]) / static_cast<double>(t.size());
      if (counts[p] > 0) seen[static_cast<PropId>(p)] = 1;
    }
    fractions.push_back(std::move(f));
  }
  m.traces_ = static_cast<std::int32_t>(fractions.size());
  for (const auto& [p, _] : seen) {
    double sum = 0, sq = 0;
    for (const auto& f : fractions) {
      const double x = p < f.size() ? f[p] : 0.0;
      sum += x;
      sq += x * x;
    }
    const double n = static_cast<double>(fractions.size());
    const double mean = sum / n;
    const double var = std::max(options.variance_floor, sq / n - mean * mean);
    m.features_.push_back({p, mean, var});
  }
  return m;
}

double MlModel::feature_log_density(const Feature& f, double x) const {
  const double d = x - f.mean;
  const double density =
      std::exp(-d * d / (2 * f.variance)) / std::sqrt(2 * std::numbers::pi * f.variance);
  return std::log(std::max(density, options_.probability_floor));
}

double MlModel::log_likelihood(std::span<const std::int32_t> counts, std::int32_t steps) const {
  double ll = 0;
  for (const Feature& f : features_) {
    const double c = f.prop < counts.size() ? counts[f.prop] : 0;
    ll += feature_log_density(f, steps > 0 ? c / steps : 0.0);
  }
  return ll;
}

double MlModel::log_likelihood(const Pmts& trace) const {
  const auto counts = true_step_counts(trace);
  return log_likelihood(counts, static_cast<std::int32_t>(trace.size()));
}

nlohmann::json MlModel::to_json(const SymbolTable& symbols) const {
  nlohmann::json feats = nlohmann::json::array();
  for (const Feature& f : features_) {
    feats.push_back({{"p", symbols.name(f.prop)}, {"mean", f.mean}, {"variance", f.variance}});
  }
  return {{"format", "verbd.ml/1"},
          {"traces", traces_},
          {"variance_floor", options_.variance_floor},
          {"probability_floor", options_.probability_floor},
          {"features", std::move(feats)}};
}

Result<MlModel> MlModel::from_json(const nlohmann::json& j, SymbolTable& symbols) {
  try {
    if (!j.is_object() || j.value("format", "") != "verbd.ml/1") {
      return Error{"expected an object with \"format\": \"verbd.ml/1\"", "format"};
    }
    MlModel m;
    m.traces_ = json_integer<std::int32_t>(j.at("traces"));
    m.options_.variance_floor = j.at("variance_floor").get<double>();
    m.options_.probability_floor = j.at("probability_floor").get<double>();
    if (!(m.options_.variance_floor > 0) || !(m.options_.probability_floor > 0)) {
      return Error{"floors must be positive", "variance_floor"};
    }
    const auto& feats = j.at("features");
    for (std::size_t i = 0; i < feats.size(); ++i) {
      Feature f{symbols.intern(feats[i].at("p").get<std::string>()), feats[i].at("mean").get<double>(),
                feats[i].at("variance").get<double>()};
      if (!(f.variance > 0)) return Error{"must be positive", "features[" + std::to_string(i) + "].variance"};
      m.features_.push_back(f);
    }
    std::sort(m.features_.begin(), m.features_.end(),
              [](const Feature& a, const Feature& b) { return a.prop < b.prop; });
    return m;
  } catch (const nlohmann::json::exception& e) {
    return Error{std::string("malformed ML model JSON: ") + e.what(), ""};
  }
}

}  // namespace verbd
