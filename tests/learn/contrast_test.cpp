// Contrast views: shared tokens lose the weight a rival class gives them,
// repeated keys count together, a view left empty keeps its weights; and
// the option survives a signature's JSON.
#include "core/learn/contrast.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace verbd {
namespace {

TEST(ContrastViews, SharedTokensLoseWhatTheRivalHolds) {
  // f_A: 1 -> 4/4, 2 -> 4/4, 3 -> 2/4; f_B: 1 -> 4/4, 4 -> 2/4.
  const SignatureView a({1, 2, 3}, {4, 4, 2}, SignatureDistance::kOriginal);
  const SignatureView b({1, 4}, {4, 2});
  const auto out = contrast_views({a, b}, {4, 4});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].keys(), (std::vector<TokenKey>{2, 3}));
  EXPECT_EQ(out[0].weights(), (std::vector<std::int32_t>{4 * kContrastScale, 2 * kContrastScale}));
  EXPECT_EQ(out[0].measure(), SignatureDistance::kOriginal);
  EXPECT_EQ(out[1].keys(), (std::vector<TokenKey>{4}));
  EXPECT_EQ(out[1].weights(), (std::vector<std::int32_t>{2 * kContrastScale}));
}

TEST(ContrastViews, RepeatedKeysCountTogetherAndAnEmptiedViewKeepsItsWeights) {
  // f_A(1) = (2 + 2) / 2 = 2, f_B(1) = 2 / 2 = 1: A keeps half, B nothing.
  const SignatureView a({1, 1}, {2, 2});
  const SignatureView b({1}, {2});
  const auto out = contrast_views({a, b}, {2, 2});
  EXPECT_EQ(out[0].weights(), (std::vector<std::int32_t>{kContrastScale, kContrastScale}));
  EXPECT_EQ(out[1].keys(), (std::vector<TokenKey>{1}));
  EXPECT_EQ(out[1].weights(), (std::vector<std::int32_t>{2}));
  // One class alone has no rival: its view is its own, scaled.
  const auto alone = contrast_views({b}, {2});
  EXPECT_EQ(alone[0].weights(), (std::vector<std::int32_t>{2 * kContrastScale}));
}

TEST(ContrastOption, SurvivesTheSignaturesJsonAndOldJsonReadsAsOff) {
  SymbolTable t;
  SignatureOptions o;
  o.contrast = true;
  Signature s(o);
  const AllenToken tok{t.intern("p"), AllenRelation::kBefore, t.intern("q")};
  s.update(std::vector<TokenKey>{tok.key()});
  auto j = s.to_json(t);
  SymbolTable t2;
  auto back = Signature::from_json(j, t2);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_TRUE(back->options().contrast);
  j["options"].erase("contrast");
  back = Signature::from_json(j, t2);
  ASSERT_TRUE(back.ok());
  EXPECT_FALSE(back->options().contrast);
  j["options"]["contrast"] = 1;
  EXPECT_FALSE(Signature::from_json(j, t2).ok());
}

}  // namespace
}  // namespace verbd
