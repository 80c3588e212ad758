// The Kollar maximum-likelihood baseline on hand-computed fractions.
#include "core/learn/ml_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

namespace verbd {
namespace {

TEST(MlModel, FitsOneGaussianPerPropositionOnTimeFractions) {
  SymbolTable sym;
  const PropId a = sym.intern("A(x)"), b = sym.intern("B(x)");
  // Trace 1 (4 steps): A true at 2 → 0.5, B at 4 → 1.0.
  // Trace 2 (2 steps): A true at 2 → 1.0, B at 0 → 0.0.
  const Pmts t1 = {State({a, b}), State({a, b}), State({b}), State({b})};
  const Pmts t2 = {State({a}), State({a})};
  const MlModel m = MlModel::fit({t1, t2});
  ASSERT_EQ(m.features().size(), 2u);
  // A: mean 0.75, variance ((0.5-0.75)^2 + (1-0.75)^2)/2 = 0.0625.
  EXPECT_EQ(m.features()[0].prop, a);
  EXPECT_DOUBLE_EQ(m.features()[0].mean, 0.75);
  EXPECT_DOUBLE_EQ(m.features()[0].variance, 0.0625);
  // B: mean 0.5, variance 0.25.
  EXPECT_DOUBLE_EQ(m.features()[1].mean, 0.5);
  EXPECT_DOUBLE_EQ(m.features()[1].variance, 0.25);
  // A trace with A at 3/4 of its steps and B never:
  // log N(0.75; 0.75, 0.0625) + log N(0; 0.5, 0.25).
  const Pmts q = {State({a}), State({a}), State({a}), State()};
  auto logn = [](double x, double mu, double var) {
    return -(x - mu) * (x - mu) / (2 * var) - 0.5 * std::log(2 * std::numbers::pi * var);
  };
  EXPECT_NEAR(m.log_likelihood(q), logn(0.75, 0.75, 0.0625) + logn(0.0, 0.5, 0.25), 1e-12);
  // The incremental form agrees.
  EXPECT_NEAR(m.log_likelihood(true_step_counts(q), 4), m.log_likelihood(q), 1e-12);
}

TEST(MlModel, FloorsKeepLikelihoodsFinite) {
  SymbolTable sym;
  const PropId a = sym.intern("A(x)");
  // Every trace has A all the time: variance 0 → floored at 1e-3.
  const MlModel m = MlModel::fit({{State({a})}, {State({a}), State({a})}});
  EXPECT_DOUBLE_EQ(m.features()[0].variance, 1e-3);
  // Far from the mean the density is below the floor: log(1e-6).
  EXPECT_NEAR(m.log_likelihood(Pmts{State()}), std::log(1e-6), 1e-12);
}

TEST(MlModel, JsonRoundTrip) {
  SymbolTable sym;
  const MlModel m = MlModel::fit({{State({sym.intern("A(x)")}), State()}});
  SymbolTable other;
  auto back = MlModel::from_json(m.to_json(sym), other);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->to_json(other), m.to_json(sym));
  EXPECT_FALSE(MlModel::from_json(nlohmann::json{{"format", "x"}}, other).ok());
}

}  // namespace
}  // namespace verbd
