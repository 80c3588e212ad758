// Weighted Needleman–Wunsch: small cases worked by hand (ties and gaps),
// then randomized checks against a naive O(nm) DP: step for step for the
// sparse traceback at every size (also block by block) and for the dense
// one on the full matrix; the score past its Hirschberg split.
#include "core/learn/alignment.h"
#include "core/learn/token_counts.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace verbd {
namespace {

using Op = AlignOp;
constexpr TokenKey A = 11, B = 12, C = 13, D = 14, X = 20, Y = 21;

struct Step {
  Op op;
  std::uint32_t sig, seq;
  friend bool operator==(const Step&, const Step&) = default;
};
std::ostream& operator<<(std::ostream& o, const Step& s) {
  const char* n = s.op == Op::kMatch ? "M" : s.op == Op::kInsert ? "I" : "D";
  return o << n << "(" << s.sig << "," << s.seq << ")";
}
Step M(std::uint32_t i, std::uint32_t j) {
  return {Op::kMatch, i, j};
}
Step I(std::uint32_t j) {
  return {Op::kInsert, 0, j};
}  // sequence token j inserted
Step Del(std::uint32_t i) {
  return {Op::kDelete, i, 0};
}  // signature token i skipped

std::vector<Step> steps(const Alignment& a) {
  std::vector<Step> out;
  for (const auto& s : a.steps) {
    out.push_back({s.op, s.op == Op::kInsert ? 0 : s.sig, s.op == Op::kDelete ? 0 : s.seq});
  }
  return out;
}

struct Case {
  std::vector<TokenKey> sig;
  std::vector<std::int32_t> w;
  std::vector<TokenKey> seq;
  AlignmentCosts costs;
};

Alignment run(const Case& c) {
  const Alignment a = align(c.sig, c.w, c.seq, c.costs);
  EXPECT_EQ(alignment_score(c.sig, c.w, c.seq, c.costs), a.score);
  return a;
}

TEST(Alignment, IdenticalSequencesMatchEverything) {
  // Each match scores weight + 1: 3 * 2 = 6.
  const Alignment a = run({{A, B, C}, {1, 1, 1}, {A, B, C}, {}});
  EXPECT_EQ(a.score, 6);
  EXPECT_EQ(steps(a), (std::vector<Step>{M(0, 0), M(1, 1), M(2, 2)}));
}

TEST(Alignment, SkippedSignatureTokenCostsItsWeight) {
  // sig A2 B1 C3 vs A C: match A (2+1), skip B (-1), match C (3+1) = 6.
  const Alignment a = run({{A, B, C}, {2, 1, 3}, {A, C}, {}});
  EXPECT_EQ(a.score, 6);
  EXPECT_EQ(steps(a), (std::vector<Step>{M(0, 0), Del(1), M(1 + 1, 1)}));
}

TEST(Alignment, InsertedSequenceTokenIsFreeByDefault) {
  // sig A C vs A B C: match, insert B (0), match = 4.
  const Alignment a = run({{A, C}, {1, 1}, {A, B, C}, {}});
  EXPECT_EQ(a.score, 4);
  EXPECT_EQ(steps(a), (std::vector<Step>{M(0, 0), I(1), M(1, 2)}));
}

TEST(Alignment, EmptySides) {
  const Alignment none = run({{}, {}, {}, {}});
  EXPECT_EQ(none.score, 0);
  EXPECT_TRUE(none.steps.empty());
  // Only inserts: free, or 2 each with skip_sequence = 2.
  EXPECT_EQ(steps(run({{}, {}, {A, B}, {}})), (std::vector<Step>{I(0), I(1)}));
  EXPECT_EQ(run({{}, {}, {A, B}, {1, 1, 2}}).score, -4);
  // Only deletes: -(2 + 3).
  const Alignment del = run({{A, B}, {2, 3}, {}, {}});
  EXPECT_EQ(del.score, -5);
  EXPECT_EQ(steps(del), (std::vector<Step>{Del(0), Del(1)}));
}

TEST(Alignment, TieMatchVersusInsertTakesTheMatchAtTheEnd) {
  // sig A vs A A: matching either A scores 2. Tracing back from the end the
  // match is preferred, so the signature's A goes with the last A.
  const Alignment a = run({{A}, {1}, {A, A}, {}});
  EXPECT_EQ(a.score, 2);
  EXPECT_EQ(steps(a), (std::vector<Step>{I(0), M(0, 1)}));
}

TEST(Alignment, TieMatchVersusDeleteTakesTheMatchAtTheEnd) {
  // sig A1 A1 vs A: match one (2) and skip the other (-1) = 1 either way;
  // from the end the match wins, so the second signature A is matched.
  const Alignment a = run({{A, A}, {1, 1}, {A}, {}});
  EXPECT_EQ(a.score, 1);
  EXPECT_EQ(steps(a), (std::vector<Step>{Del(0), M(1, 0)}));
  // Unequal weights decide: A3 A1 -> match the first (4 - 1 = 3 > 2 - 3).
  const Alignment w = run({{A, A}, {3, 1}, {A}, {}});
  EXPECT_EQ(w.score, 3);
  EXPECT_EQ(steps(w), (std::vector<Step>{M(0, 0), Del(1)}));
}

TEST(Alignment, TieInsertVersusDeleteTakesTheInsertAtTheEnd) {
  // sig X vs Y: no match; skip X (-1) and insert Y (0) in either order. From
  // the end the insert is preferred, so the delete comes first.
  const Alignment a = run({{X}, {1}, {Y}, {}});
  EXPECT_EQ(a.score, -1);
  EXPECT_EQ(steps(a), (std::vector<Step>{Del(0), I(0)}));
  // Two of each: D D I I.
  EXPECT_EQ(steps(run({{X, X}, {1, 1}, {Y, Y}, {}})),
            (std::vector<Step>{Del(0), Del(1), I(0), I(1)}));
}

TEST(Alignment, MismatchesAreNeverAligned) {
  // sig A1 B5 vs B A: crossing, one of them only. Match B: 6 - 1 = 5;
  // match A: 2 - 5 = -3. Traced from the end: insert the last A, match B,
  // skip A.
  const Alignment a = run({{A, B}, {1, 5}, {B, A}, {}});
  EXPECT_EQ(a.score, 5);
  EXPECT_EQ(steps(a), (std::vector<Step>{Del(0), M(1, 0), I(1)}));
  const std::vector<TokenKey> sig = {A, B}, seq = {B, A};
  for (const auto& s : a.steps) {
    if (s.op == Op::kMatch) {
      EXPECT_EQ(sig[s.sig], seq[s.seq]);
    }
  }
}

TEST(Alignment, InsertCostChangesTheAlignment) {
  // sig A5 B1 C1 vs B C A.
  //   match A only:  6 - 1 - 1 - 2c       =  4 - 2c
  //   match B and C: 2 + 2 - 5 - c        = -1 - c
  // c = 0: A (4). c = 6: B, C (-7 beats -8).
  const Case c0{{A, B, C}, {5, 1, 1}, {B, C, A}, {1, 1, 0}};
  const Alignment a0 = run(c0);
  EXPECT_EQ(a0.score, 4);
  EXPECT_EQ(steps(a0), (std::vector<Step>{I(0), I(1), M(0, 2), Del(1), Del(2)}));
  const Case c6{{A, B, C}, {5, 1, 1}, {B, C, A}, {1, 1, 6}};
  const Alignment a6 = run(c6);
  EXPECT_EQ(a6.score, -7);
  EXPECT_EQ(steps(a6), (std::vector<Step>{Del(0), M(1, 0), M(2, 1), I(2)}));
}

TEST(Alignment, MatchBonusAndSkipCost) {
  // Match scores weight + match_bonus.
  EXPECT_EQ(run({{A}, {4}, {A}, {1, 1, 0}}).score, 5);
  EXPECT_EQ(run({{A}, {4}, {A}, {0, 1, 0}}).score, 4);
  EXPECT_EQ(run({{A}, {4}, {A}, {3, 1, 0}}).score, 7);
  // Skipping costs weight * skip_signature_per_weight: A4 B2 vs A.
  EXPECT_EQ(run({{A, B}, {4, 2}, {A}, {1, 1, 0}}).score, 5 - 2);
  EXPECT_EQ(run({{A, B}, {4, 2}, {A}, {1, 3, 0}}).score, 5 - 6);
  EXPECT_EQ(run({{A, B}, {4, 2}, {A}, {1, 0, 0}}).score, 5);
  // Weight 0: matching still scores the bonus.
  EXPECT_EQ(run({{A, B}, {0, 0}, {A, B}, {}}).score, 2);
}

TEST(Alignment, LargeWeightsUse64BitScores) {
  // Two matches of weight 2^30 each: 2 * (2^30 + 1), past the int32 range.
  const std::int32_t w = 1 << 30;
  const Alignment a = run({{A, B}, {w, w}, {A, B}, {}});
  EXPECT_EQ(a.score, 2 * (std::int64_t{w} + 1));
  EXPECT_EQ(steps(a), (std::vector<Step>{M(0, 0), M(1, 1)}));
  EXPECT_EQ(matched_weight(std::vector<TokenKey>{A, B}, std::vector<std::int32_t>{w, w},
                           std::vector<TokenKey>{B, A, B}),
            2 * std::int64_t{w});
}

TEST(MatchedWeight, SmallCases) {
  // A weighted LCS: gaps free on both sides. sig A1 B5 C1 vs C B A: only
  // one token can be matched; B's weight 5 wins.
  const std::vector<TokenKey> sig = {A, B, C};
  EXPECT_EQ(matched_weight(sig, std::vector<std::int32_t>{1, 5, 1}, std::vector<TokenKey>{C, B, A}),
            5);
  // vs A C: A and C, 1 + 1 = 2 (B skipped for free).
  EXPECT_EQ(matched_weight(sig, std::vector<std::int32_t>{1, 5, 1}, std::vector<TokenKey>{A, C}),
            2);
  // vs A B C: everything.
  EXPECT_EQ(
      matched_weight(sig, std::vector<std::int32_t>{1, 5, 1}, std::vector<TokenKey>{A, D, B, C}),
      7);
  EXPECT_EQ(matched_weight(sig, std::vector<std::int32_t>{1, 5, 1}, std::vector<TokenKey>{}), 0);
  EXPECT_EQ(matched_weight({}, {}, std::vector<TokenKey>{A}), 0);
}

// ---- Naive references --------------------------------------------------

// The documented scoring, directly (no transformation), with the
// documented traceback preference: match, then insert, then delete.
Alignment naive_align(const Case& c) {
  const std::size_t n = c.sig.size(), m = c.seq.size();
  const std::int64_t bonus = c.costs.match_bonus, g = c.costs.skip_signature_per_weight,
                     ins = c.costs.skip_sequence;
  std::vector<std::int64_t> h((n + 1) * (m + 1));
  auto H = [&](std::size_t i, std::size_t j) -> std::int64_t& { return h[i * (m + 1) + j]; };
  for (std::size_t j = 0; j <= m; ++j) H(0, j) = -ins * static_cast<std::int64_t>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    H(i, 0) = H(i - 1, 0) - g * c.w[i - 1];
    for (std::size_t j = 1; j <= m; ++j) {
      std::int64_t best = std::max(H(i - 1, j) - g * c.w[i - 1], H(i, j - 1) - ins);
      if (c.sig[i - 1] == c.seq[j - 1]) best = std::max(best, H(i - 1, j - 1) + c.w[i - 1] + bonus);
      H(i, j) = best;
    }
  }
  Alignment out;
  out.score = H(n, m);
  std::size_t i = n, j = m;
  std::vector<AlignStep> rev;
  while (i > 0 || j > 0) {
    if (i > 0 && j > 0 && c.sig[i - 1] == c.seq[j - 1] &&
        H(i, j) == H(i - 1, j - 1) + c.w[i - 1] + bonus) {
      rev.push_back(
          {Op::kMatch, static_cast<std::uint32_t>(i - 1), static_cast<std::uint32_t>(j - 1)});
      --i, --j;
    } else if (j > 0 && H(i, j) == H(i, j - 1) - ins) {
      rev.push_back({Op::kInsert, 0, static_cast<std::uint32_t>(j - 1)});
      --j;
    } else {
      rev.push_back({Op::kDelete, static_cast<std::uint32_t>(i - 1), 0});
      --i;
    }
  }
  out.steps.assign(rev.rbegin(), rev.rend());
  return out;
}

// Score only, two rows (for the large cases).
std::int64_t naive_score(const Case& c) {
  const std::size_t n = c.sig.size(), m = c.seq.size();
  const std::int64_t bonus = c.costs.match_bonus, g = c.costs.skip_signature_per_weight,
                     ins = c.costs.skip_sequence;
  std::vector<std::int64_t> prev(m + 1), cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = -ins * static_cast<std::int64_t>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    const std::int64_t skip = g * c.w[i - 1], gain = c.w[i - 1] + bonus;
    const TokenKey a = c.sig[i - 1];
    cur[0] = prev[0] - skip;
    for (std::size_t j = 1; j <= m; ++j) {
      std::int64_t best = std::max(prev[j] - skip, cur[j - 1] - ins);
      if (a == c.seq[j - 1]) best = std::max(best, prev[j - 1] + gain);
      cur[j] = best;
    }
    std::swap(prev, cur);
  }
  return prev[m];
}

std::int64_t naive_weighted_lcs(const std::vector<TokenKey>& sig,
                                const std::vector<std::int32_t>& w,
                                const std::vector<TokenKey>& seq) {
  std::vector<std::int64_t> prev(seq.size() + 1, 0), cur(seq.size() + 1, 0);
  for (std::size_t i = 1; i <= sig.size(); ++i) {
    for (std::size_t j = 1; j <= seq.size(); ++j) {
      cur[j] = std::max(prev[j], cur[j - 1]);
      if (sig[i - 1] == seq[j - 1]) cur[j] = std::max(cur[j], prev[j - 1] + w[i - 1]);
    }
    std::swap(prev, cur);
  }
  return prev[seq.size()];
}

// The steps form a valid alignment (each token once, in order, matches on
// equal tokens) and add up to the reported score.
void expect_valid(const Case& c, const Alignment& a) {
  std::size_t i = 0, j = 0;
  std::int64_t score = 0;
  for (const auto& s : a.steps) {
    switch (s.op) {
      case Op::kMatch:
        ASSERT_EQ(s.sig, i);
        ASSERT_EQ(s.seq, j);
        ASSERT_EQ(c.sig[i], c.seq[j]);
        score += c.w[i] + c.costs.match_bonus;
        ++i, ++j;
        break;
      case Op::kInsert:
        ASSERT_EQ(s.seq, j);
        score -= c.costs.skip_sequence;
        ++j;
        break;
      case Op::kDelete:
        ASSERT_EQ(s.sig, i);
        score -= std::int64_t{c.w[i]} * c.costs.skip_signature_per_weight;
        ++i;
        break;
    }
  }
  EXPECT_EQ(i, c.sig.size());
  EXPECT_EQ(j, c.seq.size());
  EXPECT_EQ(score, a.score);
}

Case random_case(std::mt19937_64& rng, std::size_t n, std::size_t m, std::uint64_t alphabet,
                 std::int32_t max_w, const AlignmentCosts& costs) {
  Case c;
  c.costs = costs;
  for (std::size_t i = 0; i < n; ++i) {
    c.sig.push_back(1000 + rng() % alphabet);
    c.w.push_back(static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(max_w + 1)));
  }
  for (std::size_t j = 0; j < m; ++j) c.seq.push_back(1000 + rng() % alphabet);
  return c;
}

TEST(Alignment, RandomSmallCasesEqualTheNaiveDpStepForStep) {
  // Small enough for the full matrix: the steps themselves must follow the
  // documented tie-break, in both kernels (skip_sequence 0 and > 0).
  std::mt19937_64 rng(7);
  const std::vector<AlignmentCosts> costs = {{1, 1, 0}, {0, 0, 0}, {2, 1, 0}, {1, 2, 0},
                                             {1, 1, 1}, {1, 0, 3}, {0, 1, 2}, {2, 2, 1}};
  for (int rep = 0; rep < 1500; ++rep) {
    const auto& k = costs[static_cast<std::size_t>(rep) % costs.size()];
    const Case c = random_case(rng, rng() % 25, rng() % 25, 1 + rng() % 5,
                               1 + static_cast<std::int32_t>(rng() % 4), k);
    const Alignment got = align(c.sig, c.w, c.seq, c.costs);
    const Alignment want = naive_align(c);
    ASSERT_EQ(got.score, want.score) << "rep " << rep;
    ASSERT_EQ(alignment_score(c.sig, c.w, c.seq, c.costs), want.score) << "rep " << rep;
    ASSERT_EQ(steps(got), steps(want)) << "rep " << rep;
    ASSERT_EQ(matched_weight(c.sig, c.w, c.seq), naive_weighted_lcs(c.sig, c.w, c.seq))
        << "rep " << rep;
  }
}

TEST(Alignment, RandomCasesWithLargeWeights) {
  // Weights up to 2^27 over 30 tokens overflow the 32-bit kernels' bound
  // (2^30): the 64-bit path, in both kernels.
  std::mt19937_64 rng(13);
  for (int rep = 0; rep < 200; ++rep) {
    const AlignmentCosts k{1, 1, rep % 2 ? 0 : 2};
    Case c = random_case(rng, 30, 1 + rng() % 30, 1 + rng() % 4, 1, k);
    for (auto& w : c.w) w = static_cast<std::int32_t>(rng() % (std::uint64_t{1} << 27));
    const Alignment got = align(c.sig, c.w, c.seq, c.costs);
    const Alignment want = naive_align(c);
    ASSERT_EQ(got.score, want.score) << "rep " << rep;
    ASSERT_EQ(alignment_score(c.sig, c.w, c.seq, c.costs), want.score) << "rep " << rep;
    ASSERT_EQ(steps(got), steps(want)) << "rep " << rep;
    ASSERT_EQ(matched_weight(c.sig, c.w, c.seq), naive_weighted_lcs(c.sig, c.w, c.seq))
        << "rep " << rep;
  }
}

TEST(Alignment, RandomMediumCasesEqualTheNaiveScore) {
  std::mt19937_64 rng(11);
  for (int rep = 0; rep < 60; ++rep) {
    const AlignmentCosts k{1, 1, rep % 2 ? 0 : 1 + rep % 3};
    const Case c = random_case(rng, 50 + rng() % 300, 50 + rng() % 300, 1 + rng() % 40, 6, k);
    const Alignment got = align(c.sig, c.w, c.seq, c.costs);
    ASSERT_EQ(got.score, naive_score(c)) << "rep " << rep;
    ASSERT_EQ(alignment_score(c.sig, c.w, c.seq, c.costs), got.score);
    expect_valid(c, got);
    ASSERT_EQ(matched_weight(c.sig, c.w, c.seq), naive_weighted_lcs(c.sig, c.w, c.seq));
  }
}

// True when every match gain is positive: the exact sparse traceback.
bool positive_gains(const Case& c) {
  return std::all_of(c.w.begin(), c.w.end(), [&](std::int32_t w) {
    return std::int64_t{w} * (1 + c.costs.skip_signature_per_weight) + c.costs.match_bonus > 0;
  });
}

TEST(Alignment, RandomMediumSparseCasesEqualTheNaiveDpStepForStep) {
  // skip_sequence 0 with positive gains: the traceback over match chains
  // follows the documented tie-break at any size; few symbols make many ties.
  std::mt19937_64 rng(17);
  for (int rep = 0; rep < 80; ++rep) {
    const AlignmentCosts k{1 + rep % 2, rep % 3, 0};
    const Case c = random_case(rng, 50 + rng() % 400, 50 + rng() % 400, 1 + rng() % 12,
                               1 + static_cast<std::int32_t>(rng() % 5), k);
    ASSERT_TRUE(positive_gains(c));
    const Alignment want = naive_align(c);
    ASSERT_EQ(steps(align(c.sig, c.w, c.seq, c.costs)), steps(want)) << "rep " << rep;
  }
}

TEST(Alignment, BlockByBlockTracebackEqualsTheNaiveDpStepForStep) {
  // A budget far below the number of matches forces the traceback to keep
  // block start rows and recompute each block's match values.
  std::mt19937_64 rng(19);
  for (int rep = 0; rep < 120; ++rep) {
    const Case c = random_case(rng, rng() % 200, rng() % 200, 1 + rng() % 6,
                               1 + static_cast<std::int32_t>(rng() % 4), {1, 1, 0});
    const Alignment want = naive_align(c);
    for (std::size_t budget : {std::size_t{0}, std::size_t{1}, std::size_t{37}, std::size_t{500}}) {
      const Alignment got = detail::align_with_chain_budget(c.sig, c.w, c.seq, c.costs, budget);
      ASSERT_EQ(got.score, want.score) << "rep " << rep << " budget " << budget;
      ASSERT_EQ(steps(got), steps(want)) << "rep " << rep << " budget " << budget;
    }
  }
}

TEST(Alignment, LargeSparseCasesEqualTheNaiveDpStepForStep) {
  // Two or three symbols: millions of matches and raised cells (the old
  // traceback split these Hirschberg-style and broke ties per block).
  std::mt19937_64 rng(3);
  const Case c = random_case(rng, 2500, 2500, 2, 3, {1, 1, 0});
  EXPECT_EQ(steps(align(c.sig, c.w, c.seq, c.costs)), steps(naive_align(c)));
  EXPECT_EQ(matched_weight(c.sig, c.w, c.seq), naive_weighted_lcs(c.sig, c.w, c.seq));
  const Case d = random_case(rng, 6000, 900, 3, 4, {2, 1, 0});
  EXPECT_EQ(steps(align(d.sig, d.w, d.seq, d.costs)), steps(naive_align(d)));
  const Case e = random_case(rng, 700, 7000, 2, 2, {1, 1, 0});
  EXPECT_EQ(steps(align(e.sig, e.w, e.seq, e.costs)), steps(naive_align(e)));
}

TEST(Alignment, ZeroGainsUseTheDenseKernelWithTheSameTieBreak) {
  // match_bonus 0 and zero weights: a zero-gain match may tie; the dense
  // kernel traces these (full matrix at this size).
  std::mt19937_64 rng(23);
  for (int rep = 0; rep < 200; ++rep) {
    Case c = random_case(rng, rng() % 60, rng() % 60, 1 + rng() % 4, 2, {0, 1, 0});
    ASSERT_EQ(steps(align(c.sig, c.w, c.seq, c.costs)), steps(naive_align(c))) << "rep " << rep;
  }
}

TEST(Alignment, HirschbergSplitDenseKernel) {
  // skip_sequence > 0: the dense kernel. (n+1)(m+1) > kFullMatrixCells
  // forces the divide-and-conquer.
  std::mt19937_64 rng(9);
  const Case c = random_case(rng, 4200, 4100, 3, 3, {1, 1, 1});
  ASSERT_GT((c.sig.size() + 1) * (c.seq.size() + 1), kFullMatrixCells);
  const Alignment got = align(c.sig, c.w, c.seq, c.costs);
  EXPECT_EQ(got.score, naive_score(c));
  EXPECT_EQ(alignment_score(c.sig, c.w, c.seq, c.costs), got.score);
  expect_valid(c, got);
  // Very unequal sides, larger insert cost.
  const Case d = random_case(rng, 20000, 900, 2, 5, {1, 2, 3});
  ASSERT_GT((d.sig.size() + 1) * (d.seq.size() + 1), kFullMatrixCells);
  const Alignment got_d = align(d.sig, d.w, d.seq, d.costs);
  EXPECT_EQ(got_d.score, naive_score(d));
  expect_valid(d, got_d);
}

}  // namespace
}  // namespace verbd

namespace verbd {
namespace {

// The matches the sparse kernels compute a value for: every pair of equal
// tokens, counted against a double loop; and the bound that align_within
// puts on them.
TEST(AlignmentWork, MatchesAreThePairsOfEqualTokensAndBoundTheAlignment) {
  std::mt19937 rng(5);
  for (int round = 0; round < 50; ++round) {
    std::vector<TokenKey> sig(rng() % 40), seq(rng() % 40);
    for (auto& t : sig) t = 1 + rng() % 4;
    for (auto& t : seq) t = 1 + rng() % 5;
    std::size_t pairs = 0;
    for (TokenKey a : sig)
      for (TokenKey b : seq) pairs += a == b;
    EXPECT_EQ(alignment_matches(sig, seq), pairs);
    const std::vector<std::int32_t> w(sig.size(), 2);
    const Alignment full = align(sig, w, seq);
    const auto within = align_within(sig, w, seq, {}, pairs);
    ASSERT_TRUE(within.has_value());
    EXPECT_EQ(within->score, full.score);
    EXPECT_EQ(within->steps.size(), full.steps.size());
    if (pairs > 0) {
      EXPECT_FALSE(align_within(sig, w, seq, {}, pairs - 1).has_value());
    }
  }
}

TEST(AlignmentWork, TokenCountsSumTheMatchesOfManySequencesAndCapTheQuery) {
  const std::vector<TokenKey> s1{1, 1, 2, 3}, s2{2, 2, 9};
  const std::vector<std::span<const TokenKey>> both{s1, s2};
  const TokenCounts stored(both);
  const std::vector<TokenKey> query{1, 2, 2, 2, 7};
  const TokenCounts q{std::span<const TokenKey>(query)};
  EXPECT_EQ(stored.matches(q), alignment_matches(s1, query) + alignment_matches(s2, query));  // 2·1 + 3·3 = 11
  EXPECT_EQ(stored.matches(q), 11u);
  EXPECT_EQ(stored.matches(q, 1), 2u * 1 + 3u * 1);  // each query count capped at 1
  EXPECT_EQ(stored.distinct(), 4u);
  EXPECT_EQ(TokenCounts().matches(q), 0u);
  // Saturating, not wrapping.
  const std::vector<TokenKey> many(1000, 5);
  const TokenCounts m{std::span<const TokenKey>(many)};
  EXPECT_EQ(m.matches(m), 1'000'000u);
}

}  // namespace
}  // namespace verbd
