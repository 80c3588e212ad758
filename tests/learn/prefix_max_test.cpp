// PrefixMax (the staircase of prefix maxima) against a plain array scanned
// on every query, on random raises with many equal values, small and zero
// or negative ones, in any column order; steps()/restore() round trips.
#include "core/learn/prefix_max.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace verbd {
namespace {

// The reference: the largest value raised at each column, scanned.
template <typename S>
struct Naive {
  std::vector<S> at;
  explicit Naive(std::size_t m) : at(m, S{0}) {}
  S below(std::size_t c) const {
    S best{0};
    for (std::size_t x = 0; x < c; ++x) best = std::max(best, at[x]);
    return best;
  }
  void raise(std::size_t c, S v) { at[c] = std::max(at[c], v); }
};

template <typename S>
void check_random(std::uint64_t seed, std::size_t m, int ops, S max_value) {
  std::mt19937_64 rng(seed);
  PrefixMax<S> pm(m);
  Naive<S> naive(m);
  for (int k = 0; k < ops; ++k) {
    const std::size_t c = rng() % m;
    const auto r = static_cast<S>(rng() % static_cast<std::uint64_t>(max_value + 3)) - S{2};
    switch (rng() % 3) {
      case 0:
        pm.raise(c, r);
        naive.raise(c, r);
        break;
      case 1: {  // as the kernels use it: a gain on top of the value below
        const S v = pm.extend(c, r);
        ASSERT_EQ(v, naive.below(c) + r) << "seed " << seed << " op " << k;
        naive.raise(c, v);
        break;
      }
      default: break;
    }
    const std::size_t q = rng() % (m + 1);
    ASSERT_EQ(pm.below(q), naive.below(q)) << "seed " << seed << " op " << k << " column " << q;
  }
  for (std::size_t q = 0; q <= m; ++q) ASSERT_EQ(pm.below(q), naive.below(q)) << "column " << q;
}

TEST(PrefixMax, RandomRaisesEqualAScannedArray) {
  // Sizes around the word and summary boundaries (64, 64², one level more).
  for (std::size_t m : {1, 2, 63, 64, 65, 200, 4095, 4096, 4097, 9000}) {
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      check_random<std::int32_t>(seed * 31 + m, m, 3000, 5);      // many ties
      check_random<std::int64_t>(seed * 37 + m, m, 800, 1 << 20);  // few ties
    }
  }
}

TEST(PrefixMax, LargeSparseRaises) {
  // Columns far apart across a three-level summary (262 144 columns).
  check_random<std::int32_t>(5, std::size_t{1} << 18, 2000, 50);
}

TEST(PrefixMax, EmptyAndNothingRaised) {
  PrefixMax<std::int32_t> none(0);
  EXPECT_EQ(none.below(0), 0);
  PrefixMax<std::int32_t> pm(100);
  EXPECT_EQ(pm.below(100), 0);
  pm.raise(10, 0);  // not above the 0 below it: no step
  pm.raise(20, -4);
  EXPECT_TRUE(pm.steps().empty());
  pm.raise(50, 3);
  EXPECT_EQ(pm.below(50), 0);
  EXPECT_EQ(pm.below(51), 3);
  EXPECT_EQ(pm.below(100), 3);
}

TEST(PrefixMax, ARaiseCoversTheStepsItExceeds) {
  PrefixMax<std::int32_t> pm(10);
  pm.raise(5, 2);
  pm.raise(7, 4);
  pm.raise(9, 9);
  pm.raise(3, 4);  // covers 5 and equals 7: both go
  using Steps = PrefixMax<std::int32_t>::Steps;
  EXPECT_EQ(pm.steps(), (Steps{{3, 4}, {9, 9}}));
  pm.raise(9, 5);  // below what is there: nothing changes
  pm.raise(0, 1);
  EXPECT_EQ(pm.steps(), (Steps{{0, 1}, {3, 4}, {9, 9}}));
}

TEST(PrefixMax, RestoreGoesBackToASavedState) {
  std::mt19937_64 rng(3);
  const std::size_t m = 5000;
  PrefixMax<std::int32_t> pm(m);
  for (int k = 0; k < 700; ++k) pm.raise(rng() % m, static_cast<std::int32_t>(rng() % 40));
  const auto saved = pm.steps();
  std::vector<std::int32_t> before(m + 1);
  for (std::size_t q = 0; q <= m; ++q) before[q] = pm.below(q);
  for (int k = 0; k < 700; ++k) pm.raise(rng() % m, static_cast<std::int32_t>(rng() % 80));
  pm.restore(saved);
  EXPECT_EQ(pm.steps(), saved);
  for (std::size_t q = 0; q <= m; ++q) ASSERT_EQ(pm.below(q), before[q]) << "column " << q;
  pm.restore({});
  EXPECT_EQ(pm.below(m), 0);
}

}  // namespace
}  // namespace verbd
