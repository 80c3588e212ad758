// Bit-parallel LCS against a naive DP, across 64-bit word boundaries and
// for both the sparse and the dense match-vector paths; the k-NN distance.
#include "core/learn/lcs.h"

#include <gtest/gtest.h>

#include <random>

namespace verbd {
namespace {

std::size_t naive_lcs(const std::vector<TokenKey>& a, const std::vector<TokenKey>& b) {
  std::vector<std::size_t> prev(b.size() + 1, 0), cur(b.size() + 1, 0);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = a[i - 1] == b[j - 1] ? prev[j - 1] + 1 : std::max(prev[j], cur[j - 1]);
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<TokenKey> from_string(const std::string& s) {
  return {s.begin(), s.end()};
}

// Random tokens drawn from `alphabet` distinct 64-bit keys (scattered over
// the whole key range, as real Allen token keys are).
std::vector<TokenKey> random_seq(std::mt19937_64& rng, std::size_t n, std::uint64_t alphabet) {
  std::vector<TokenKey> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back((rng() % alphabet) * 0x9E3779B97F4A7C15ull);
  return out;
}

TEST(Lcs, HandWorked) {
  // The textbook example: LCS(ABCBDAB, BDCABA) = 4 (e.g. BCBA).
  EXPECT_EQ(lcs_length(from_string("ABCBDAB"), from_string("BDCABA")), 4u);
  EXPECT_EQ(lcs_length(from_string("BDCABA"), from_string("ABCBDAB")), 4u);
  EXPECT_EQ(lcs_length(from_string("ABC"), from_string("ABC")), 3u);
  EXPECT_EQ(lcs_length(from_string("ABC"), from_string("CBA")), 1u);
  EXPECT_EQ(lcs_length(from_string("ABC"), from_string("XYZ")), 0u);
  EXPECT_EQ(lcs_length(from_string("AAAA"), from_string("AA")), 2u);
  EXPECT_EQ(lcs_length(from_string(""), from_string("ABC")), 0u);
  EXPECT_EQ(lcs_length(from_string("ABC"), from_string("")), 0u);
  EXPECT_EQ(lcs_length(from_string(""), from_string("")), 0u);
  LcsIndex empty(std::vector<TokenKey>{});
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_EQ(empty.lcs(from_string("A")), 0u);
}

TEST(Lcs, Distance) {
  // 1 - 2·LCS/(n1+n2).
  EXPECT_DOUBLE_EQ(lcs_distance(4, 7, 6), 1.0 - 8.0 / 13.0);
  EXPECT_DOUBLE_EQ(lcs_distance(3, 3, 3), 0.0);
  EXPECT_DOUBLE_EQ(lcs_distance(0, 2, 3), 1.0);
  EXPECT_DOUBLE_EQ(lcs_distance(2, 4, 6), 0.6);
  EXPECT_DOUBLE_EQ(lcs_distance(0, 0, 0), 0.0);  // both empty
  EXPECT_DOUBLE_EQ(lcs_distance(0, 0, 5), 1.0);
}

TEST(Lcs, AllTokensEqual) {
  // A run of one token against a run of another length: min of the two.
  for (std::size_t n : {1u, 63u, 64u, 65u, 128u, 129u}) {
    for (std::size_t m : {1u, 64u, 70u, 200u}) {
      const std::vector<TokenKey> a(n, 5), b(m, 5);
      EXPECT_EQ(LcsIndex(a).lcs(b), std::min(n, m)) << n << " x " << m;
    }
  }
}

TEST(Lcs, RandomAcrossWordBoundaries) {
  std::mt19937_64 rng(1);
  const std::vector<std::size_t> lengths = {1, 2, 63, 64, 65, 127, 128, 129, 200, 1000};
  // 2 and 4 symbols: repetitive, every token gets a dense match vector.
  // 60 and 5000: rare tokens, the sparse (scratch) path.
  for (std::uint64_t alphabet : {2u, 4u, 60u, 5000u}) {
    for (std::size_t n : lengths) {
      for (std::size_t m : {1u, 63u, 64u, 65u, 200u, 1000u}) {
        const auto a = random_seq(rng, n, alphabet), b = random_seq(rng, m, alphabet);
        const std::size_t want = naive_lcs(a, b);
        ASSERT_EQ(LcsIndex(a).lcs(b), want) << "alphabet " << alphabet << ", " << n << " x " << m;
        ASSERT_EQ(LcsIndex(b).lcs(a), want) << "alphabet " << alphabet << ", " << m << " x " << n;
        ASSERT_EQ(lcs_length(a, b), want);
      }
    }
  }
}

TEST(Lcs, MixedDenseAndSparseTokens) {
  // Long sequences (32 words) in which a few tokens are frequent (dense
  // vectors) and most are rare (set bit by bit per column).
  std::mt19937_64 rng(2);
  for (int rep = 0; rep < 10; ++rep) {
    std::vector<TokenKey> a, b;
    for (int i = 0; i < 2048; ++i) a.push_back(rng() % 4 ? 7 + rng() % 3 : 100 + rng() % 3000);
    for (int i = 0; i < 1500 + rep * 100; ++i)
      b.push_back(rng() % 4 ? 7 + rng() % 3 : 100 + rng() % 3000);
    EXPECT_EQ(LcsIndex(a).lcs(b), naive_lcs(a, b)) << rep;
  }
}

TEST(Lcs, RareTokensFarApartCarryAcrossManyWords) {
  // Long sequences of mostly rare tokens: sparse columns whose carries
  // ripple across long runs of untouched words, mixed with a few frequent
  // tokens (dense vectors).
  std::mt19937_64 rng(6);
  for (int rep = 0; rep < 6; ++rep) {
    const std::size_t n = 3000 + rng() % 3000, m = 2000 + rng() % 4000;
    std::vector<TokenKey> a, b;
    for (std::size_t i = 0; i < n; ++i) a.push_back(rng() % 8 ? 100 + rng() % 1500 : rng() % 2);
    for (std::size_t j = 0; j < m; ++j) b.push_back(rng() % 8 ? 100 + rng() % 1500 : rng() % 2);
    EXPECT_EQ(LcsIndex(a).lcs(b), naive_lcs(a, b)) << rep;
    EXPECT_EQ(LcsIndex(b).lcs(a), naive_lcs(a, b)) << rep;
  }
}

TEST(Lcs, SimilarSequences) {
  // b is a with 10 % of its tokens replaced: LCS close to the length, where
  // carries run across many words.
  std::mt19937_64 rng(4);
  for (std::size_t n : {64u, 65u, 640u, 1000u}) {
    const auto a = random_seq(rng, n, 50);
    auto b = a;
    for (auto& t : b) {
      if (rng() % 10 == 0) t = rng();
    }
    EXPECT_EQ(LcsIndex(a).lcs(b), naive_lcs(a, b)) << n;
    EXPECT_EQ(LcsIndex(a).lcs(a), n);
  }
}

TEST(Lcs, IndexIsReusable) {
  // The scratch vector is cleared after each column: repeated queries on
  // one index give the same answers.
  std::mt19937_64 rng(5);
  const auto a = random_seq(rng, 700, 300);
  const LcsIndex index(a);
  EXPECT_EQ(index.size(), 700u);
  std::vector<std::vector<TokenKey>> queries;
  for (int q = 0; q < 5; ++q) queries.push_back(random_seq(rng, 300 + 100 * q, 300));
  std::vector<std::size_t> first;
  for (const auto& q : queries) first.push_back(index.lcs(q));
  for (std::size_t q = 0; q < queries.size(); ++q) {
    EXPECT_EQ(index.lcs(queries[q]), first[q]);
    EXPECT_EQ(first[q], naive_lcs(a, queries[q]));
  }
}

}  // namespace
}  // namespace verbd
