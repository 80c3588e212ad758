// TokenIds against std::unordered_map: ids in order of first sight, through
// growth, for keys that collide in their low bits.
#include "core/learn/token_ids.h"

#include <gtest/gtest.h>

#include <random>
#include <unordered_map>

namespace verbd {
namespace {

TEST(TokenIds, IdsInOrderOfFirstSight) {
  TokenIds ids;
  EXPECT_EQ(ids.find(7), TokenIds::kNone);
  EXPECT_EQ(ids.intern(7), 0u);
  EXPECT_EQ(ids.intern(0), 1u);  // key 0 is a token like any other
  EXPECT_EQ(ids.intern(7), 0u);
  EXPECT_EQ(ids.find(0), 1u);
  EXPECT_EQ(ids.find(8), TokenIds::kNone);
  EXPECT_EQ(ids.size(), 2u);
}

TEST(TokenIds, AgreesWithAHashMapThroughGrowth) {
  std::mt19937_64 rng(1);
  for (std::size_t expected : {std::size_t{0}, std::size_t{100}, std::size_t{50000}}) {
    TokenIds ids(expected);
    std::unordered_map<TokenKey, std::uint32_t> want;
    for (int i = 0; i < 40000; ++i) {
      // Keys shaped like Allen tokens (ids shifted left): many share low bits.
      const TokenKey t = (rng() % 3000) << 33 | (rng() % 50) << 3 | (rng() % 7);
      const auto it = want.try_emplace(t, static_cast<std::uint32_t>(want.size())).first;
      ASSERT_EQ(ids.intern(t), it->second) << i;
    }
    EXPECT_EQ(ids.size(), want.size());
    for (const auto& [t, id] : want) ASSERT_EQ(ids.find(t), id);
    for (int i = 0; i < 1000; ++i) {
      const TokenKey t = (3000 + rng() % 3000) << 33;
      ASSERT_EQ(ids.find(t), TokenIds::kNone);
    }
  }
}

}  // namespace
}  // namespace verbd
