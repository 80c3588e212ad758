// Signatures: update and pruning on a 3-sequence example worked by hand,
// periodic and test-time pruning, distances, JSON.
#include "core/learn/signature.h"

#include "core/learn/training.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <random>

namespace verbd {
namespace {

using ::testing::HasSubstr;
using Token = Signature::Token;

// Real Allen token keys, so the JSON tests have names.
class SignatureTest : public ::testing::Test {
 protected:
  // Kerr's measure, 1 - matched / total, unless a test says otherwise.
  static SignatureOptions original() {
    SignatureOptions o;
    o.distance = SignatureDistance::kOriginal;
    return o;
  }
  TokenKey tok(const char* p, AllenRelation r, const char* q) {
    return AllenToken{symbols.intern(p), r, symbols.intern(q)}.key();
  }
  SymbolTable symbols;
  const TokenKey A = tok("P(x)", AllenRelation::kBefore, "Q(x)");
  const TokenKey B = tok("P(x)", AllenRelation::kMeets, "Q(x)");
  const TokenKey C = tok("Q(x)", AllenRelation::kOverlaps, "R(x,)");
  const TokenKey D = tok("(x 3)", AllenRelation::kDuring, "R(x,)");
};

std::vector<std::pair<TokenKey, std::int32_t>> weighted(const Signature& s) {
  std::vector<std::pair<TokenKey, std::int32_t>> out;
  for (const Token& t : s.tokens()) out.emplace_back(t.key, t.weight);
  return out;
}
std::vector<std::uint32_t> uids(const Signature& s) {
  std::vector<std::uint32_t> out;
  for (const Token& t : s.tokens()) out.push_back(t.uid);
  return out;
}

// The worked example, default options (match weight+1, skip a signature
// token -weight, insert free):
//  S1 = A B C        -> A1 B1 C1                 uids 0 1 2, row [0 1 2]
//  S2 = A C D        -> align A1 B1 C1 with A C D: match A (2), skip B (-1),
//                       match C (2), insert D = 3
//                    -> A2 B1 C2 D1              uids 0 1 2 3, row [0 2 3]
//  S3 = D A B        -> align A2 B1 C2 D1 with D A B: match A, B (3 + 2),
//                       skip C (-2), D (-1) = 2; the new D goes in front
//                       (matching D instead scores 2 - 2 - 1 - 2 = -3)
//                    -> D1 A3 B2 C2 D1           uids 4 0 1 2 3, row [4 0 1]
class ThreeSequences : public SignatureTest {
 protected:
  void SetUp() override {
    sig.update(std::vector<TokenKey>{A, B, C});
    sig.update(std::vector<TokenKey>{A, C, D});
    sig.update(std::vector<TokenKey>{D, A, B});
  }
  Signature sig{original()};
};

TEST_F(ThreeSequences, StepByStep) {
  Signature s(original());
  EXPECT_EQ(s.count(), 0);
  s.update(std::vector<TokenKey>{A, B, C});
  EXPECT_EQ(s.count(), 1);
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 1}, {B, 1}, {C, 1}}));
  EXPECT_EQ(uids(s), (std::vector<std::uint32_t>{0, 1, 2}));
  s.update(std::vector<TokenKey>{A, C, D});
  EXPECT_EQ(weighted(s),
            (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 2}, {B, 1}, {C, 2}, {D, 1}}));
  EXPECT_EQ(uids(s), (std::vector<std::uint32_t>{0, 1, 2, 3}));
}

TEST_F(ThreeSequences, WeightsInsertionsAndRows) {
  EXPECT_EQ(sig.count(), 3);
  EXPECT_EQ(weighted(sig), (std::vector<std::pair<TokenKey, std::int32_t>>{
                               {D, 1}, {A, 3}, {B, 2}, {C, 2}, {D, 1}}));
  EXPECT_EQ(uids(sig), (std::vector<std::uint32_t>{4, 0, 1, 2, 3}));
  EXPECT_EQ(sig.rows(), (std::vector<std::vector<std::uint32_t>>{{0, 1, 2}, {0, 2, 3}, {4, 0, 1}}));
}

TEST_F(ThreeSequences, Prune) {
  Signature s = sig;
  s.prune(1);  // drops both D1
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 3}, {B, 2}, {C, 2}}));
  EXPECT_EQ(uids(s), (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(s.rows(), sig.rows());  // rows keep uids of pruned tokens
  EXPECT_EQ(s.count(), 3);
  s.prune(2);
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 3}}));
  s.prune(0);  // nothing at weight <= 0
  EXPECT_EQ(s.tokens().size(), 1u);
  s.prune(3);
  EXPECT_TRUE(s.tokens().empty());
}

TEST_F(ThreeSequences, TestTimeView) {
  // Fraction 0.5 of 3 sequences: weight >= 1.5 -> A3 B2 C2, total 7.
  const SignatureView v = sig.view();
  EXPECT_EQ(v.keys(), (std::vector<TokenKey>{A, B, C}));
  EXPECT_EQ(v.weights(), (std::vector<std::int32_t>{3, 2, 2}));
  EXPECT_EQ(v.total_weight(), 7);
  // Fraction 1: weight >= 3 -> A only. 0.9: >= 2.7 -> A. 2/3: >= 2 -> A B C.
  EXPECT_EQ(sig.view(1.0).keys(), (std::vector<TokenKey>{A}));
  EXPECT_EQ(sig.view(0.9).keys(), (std::vector<TokenKey>{A}));
  EXPECT_EQ(sig.view(2.0 / 3.0).keys(), (std::vector<TokenKey>{A, B, C}));
  // Fraction 0: everything.
  EXPECT_EQ(sig.view(0.0).keys(), (std::vector<TokenKey>{D, A, B, C, D}));
  EXPECT_EQ(sig.view(0.0).total_weight(), 9);
  // The options' fraction is the default of view().
  SignatureOptions o = original();
  o.test_fraction = 1.0;
  Signature s(o);
  for (const auto& seq :
       std::initializer_list<std::vector<TokenKey>>{{A, B, C}, {A, C, D}, {D, A, B}}) {
    s.update(seq);
  }
  EXPECT_EQ(s.view().keys(), (std::vector<TokenKey>{A}));
}

TEST_F(ThreeSequences, Distance) {
  // Against the view A3 B2 C2 (total 7): 1 - matched / 7.
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{A, B, C}), 0.0);
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{D, A, D, B, C, D}), 0.0);
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{A, C}), 1.0 - 5.0 / 7.0);
  // C A: only one of them in order; A (3) beats C (2).
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{C, A}), 1.0 - 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{D}), 1.0);
  EXPECT_DOUBLE_EQ(sig.distance(std::vector<TokenKey>{}), 1.0);
}

TEST_F(ThreeSequences, CosineDistance) {
  // 1 - m / (|w| sqrt(n)) against A3 B2 C2: |w| = sqrt(9 + 4 + 4) = sqrt(17).
  Signature c(SignatureOptions{});  // the default measure is cosine
  ASSERT_EQ(c.options().distance, SignatureDistance::kCosine);
  for (const auto& seq :
       std::initializer_list<std::vector<TokenKey>>{{A, B, C}, {A, C, D}, {D, A, B}}) {
    c.update(seq);
  }
  EXPECT_EQ(c.tokens(), sig.tokens());  // the measure does not change training
  const double n17 = std::sqrt(17.0);
  // A B C: m = 7, n = 3.
  EXPECT_NEAR(c.distance(std::vector<TokenKey>{A, B, C}), 1.0 - 7.0 / (n17 * std::sqrt(3.0)),
              1e-12);
  // A C: m = 5, n = 2.
  EXPECT_NEAR(c.distance(std::vector<TokenKey>{A, C}), 1.0 - 5.0 / (n17 * std::sqrt(2.0)), 1e-12);
  // Extra tokens count in n: D A D B C D, m = 7, n = 6.
  EXPECT_NEAR(c.distance(std::vector<TokenKey>{D, A, D, B, C, D}),
              1.0 - 7.0 / (n17 * std::sqrt(6.0)), 1e-12);
  // Nothing matched, or an empty sequence: 1.
  EXPECT_DOUBLE_EQ(c.distance(std::vector<TokenKey>{D}), 1.0);
  EXPECT_DOUBLE_EQ(c.distance(std::vector<TokenKey>{}), 1.0);
  // The same through an explicit view.
  const SignatureView v({A, B, C}, {3, 2, 2}, SignatureDistance::kCosine);
  EXPECT_NEAR(v.distance(std::vector<TokenKey>{A, C}), 1.0 - 5.0 / (n17 * std::sqrt(2.0)), 1e-12);
  // A uniform signature and its own sequence: cosine 1, distance 0.
  const SignatureView u({A, B, C, D}, {2, 2, 2, 2}, SignatureDistance::kCosine);
  EXPECT_EQ(u.distance(std::vector<TokenKey>{A, B, C, D}), 0.0);
}

TEST(SignatureDistanceNames, ParseAndPrint) {
  EXPECT_EQ(signature_distance_name(SignatureDistance::kOriginal), "original");
  EXPECT_EQ(signature_distance_name(SignatureDistance::kCosine), "cosine");
  EXPECT_EQ(parse_signature_distance("original"),
            std::optional<SignatureDistance>(SignatureDistance::kOriginal));
  EXPECT_EQ(parse_signature_distance("cosine"),
            std::optional<SignatureDistance>(SignatureDistance::kCosine));
  EXPECT_EQ(parse_signature_distance("euclid"), std::nullopt);
}

TEST_F(SignatureTest, ViewFallsBackToTheWholeSignature) {
  // S1 = A, S2 = B: no match; skipping A and inserting B tie, insert is
  // preferred from the end -> A1 B1. With fraction 1 (weight >= 2) nothing
  // survives: the whole signature is used.
  Signature s(original());
  s.update(std::vector<TokenKey>{A});
  s.update(std::vector<TokenKey>{B});
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 1}, {B, 1}}));
  const SignatureView v = s.view(1.0);
  EXPECT_EQ(v.keys(), (std::vector<TokenKey>{A, B}));
  EXPECT_EQ(v.total_weight(), 2);
  EXPECT_DOUBLE_EQ(v.distance(std::vector<TokenKey>{B}), 0.5);
}

TEST_F(SignatureTest, PeriodicPruning) {
  // Default: after every 10th update drop weight <= 3. B is in the first 3
  // sequences (weight 3), C in the first 4 (weight 4), A in all.
  Signature s(original());
  EXPECT_EQ(s.options().prune_every, 10);
  EXPECT_EQ(s.options().prune_weight, 3);
  for (int i = 0; i < 10; ++i) {
    if (i < 3) {
      s.update(std::vector<TokenKey>{A, B, C});
    } else if (i < 4) {
      s.update(std::vector<TokenKey>{A, C});
    } else {
      s.update(std::vector<TokenKey>{A});
    }
    if (i == 8) {  // after 9 updates: not pruned yet
      EXPECT_EQ(weighted(s),
                (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 9}, {B, 3}, {C, 4}}));
    }
  }
  EXPECT_EQ(s.count(), 10);
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 10}, {C, 4}}));
  EXPECT_EQ(uids(s), (std::vector<std::uint32_t>{0, 2}));
  EXPECT_EQ(s.rows().size(), 10u);
  // The threshold is absolute: at the 20th update C (4 > 3) stays.
  for (int i = 0; i < 10; ++i) s.update(std::vector<TokenKey>{A});
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 20}, {C, 4}}));
}

TEST_F(SignatureTest, PeriodicPruningOptions) {
  // Every 2nd update, drop weight <= 1.
  SignatureOptions o;
  o.prune_every = 2;
  o.prune_weight = 1;
  Signature s(o);
  s.update(std::vector<TokenKey>{A, B});
  s.update(std::vector<TokenKey>{A});  // A2 B1 -> prune B
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 2}}));
  // prune_every = 0: never.
  o.prune_every = 0;
  Signature never(o);
  for (int i = 0; i < 30; ++i) never.update(std::vector<TokenKey>{i == 0 ? B : A});
  EXPECT_EQ(weighted(never), (std::vector<std::pair<TokenKey, std::int32_t>>{{B, 1}, {A, 29}}));
}

TEST_F(SignatureTest, NoRowsWhenNotKept) {
  SignatureOptions o;
  o.keep_rows = false;
  Signature s(o);
  s.update(std::vector<TokenKey>{A, B});
  s.update(std::vector<TokenKey>{B, C});
  EXPECT_TRUE(s.rows().empty());
  // A1 B1 vs B C: match B; A skipped, C inserted -> A1 B2 C1.
  EXPECT_EQ(weighted(s), (std::vector<std::pair<TokenKey, std::int32_t>>{{A, 1}, {B, 2}, {C, 1}}));
}

class BothMeasures : public SignatureTest,
                     public ::testing::WithParamInterface<SignatureDistance> {};

TEST_P(BothMeasures, DistanceToItsOnlySequenceIsZero) {
  std::mt19937_64 rng(1);
  const std::vector<TokenKey> alphabet = {A, B, C, D};
  SignatureOptions o;
  o.distance = GetParam();
  for (int rep = 0; rep < 200; ++rep) {
    std::vector<TokenKey> seq;
    for (std::size_t i = 0, n = 1 + rng() % 40; i < n; ++i) seq.push_back(alphabet[rng() % 4]);
    Signature s(o);
    s.update(seq);
    EXPECT_EQ(s.distance(seq), 0.0) << "length " << seq.size();
    EXPECT_EQ(s.view().total_weight(), static_cast<std::int64_t>(seq.size()));
    // Any sequence: a distance in [0, 1].
    std::vector<TokenKey> other;
    for (std::size_t i = 0, n = rng() % 40; i < n; ++i) other.push_back(alphabet[rng() % 4]);
    const double d = s.distance(other);
    EXPECT_GE(d, 0.0);
    EXPECT_LE(d, 1.0);
    // Trained on the same sequence twice: still 0.
    s.update(seq);
    EXPECT_EQ(s.distance(seq), 0.0) << "length " << seq.size();
    EXPECT_EQ(s.tokens().size(), seq.size());
  }
}

INSTANTIATE_TEST_SUITE_P(Signature, BothMeasures,
                         ::testing::Values(SignatureDistance::kOriginal,
                                           SignatureDistance::kCosine),
                         [](const auto& info) {
                           return std::string(signature_distance_name(info.param));
                         });

// Invariants of training without pruning, on random sequences (some long
// enough for the Hirschberg split in the traceback):
//  - each row lists, in order, uids of tokens with the keys of its sequence;
//  - those tokens appear in the signature in the same order;
//  - a token's weight is the number of rows that name it;
//  - the total weight is the total length of the training sequences.
void check_invariants(const Signature& s, const std::vector<std::vector<TokenKey>>& seqs) {
  std::map<std::uint32_t, std::size_t> pos;
  std::map<std::uint32_t, std::int32_t> named;
  for (std::size_t i = 0; i < s.tokens().size(); ++i) pos[s.tokens()[i].uid] = i;
  ASSERT_EQ(pos.size(), s.tokens().size()) << "uids are unique";
  ASSERT_EQ(s.rows().size(), seqs.size());
  std::int64_t total = 0, length = 0;
  for (std::size_t r = 0; r < seqs.size(); ++r) {
    const auto& row = s.rows()[r];
    ASSERT_EQ(row.size(), seqs[r].size());
    length += static_cast<std::int64_t>(row.size());
    for (std::size_t j = 0; j < row.size(); ++j) {
      ASSERT_TRUE(pos.count(row[j])) << "row " << r << " names a missing uid";
      EXPECT_EQ(s.tokens()[pos[row[j]]].key, seqs[r][j]);
      if (j > 0) {
        EXPECT_LT(pos[row[j - 1]], pos[row[j]]) << "row " << r << " out of order";
      }
      ++named[row[j]];
    }
  }
  for (const auto& t : s.tokens()) {
    EXPECT_EQ(t.weight, named[t.uid]);
    total += t.weight;
  }
  EXPECT_EQ(total, length);
}

TEST_F(SignatureTest, TrainingInvariantsOnRandomSequences) {
  std::mt19937_64 rng(21);
  SignatureOptions o = original();
  o.prune_every = 0;
  for (int rep = 0; rep < 20; ++rep) {
    Signature s(o);
    std::vector<std::vector<TokenKey>> seqs;
    for (int k = 0; k < 8; ++k) {
      std::vector<TokenKey> seq;
      for (std::size_t i = 0, n = rng() % 60; i < n; ++i) seq.push_back(100 + rng() % 6);
      s.update(seq);
      seqs.push_back(seq);
    }
    check_invariants(s, seqs);
    EXPECT_EQ(s.count(), 8);
  }
}

TEST_F(SignatureTest, TrainingInvariantsOnLongSequences) {
  // 2500 tokens over 3 symbols: the alignments use the split traceback.
  std::mt19937_64 rng(22);
  SignatureOptions o = original();
  o.prune_every = 0;
  Signature s(o);
  std::vector<std::vector<TokenKey>> seqs;
  for (int k = 0; k < 3; ++k) {
    std::vector<TokenKey> seq;
    for (int i = 0; i < 2500; ++i) seq.push_back(100 + rng() % 3);
    s.update(seq);
    seqs.push_back(seq);
  }
  check_invariants(s, seqs);
}

TEST_P(BothMeasures, EmptyViewHasDistanceOne) {
  const SignatureDistance m = GetParam();
  EXPECT_DOUBLE_EQ(SignatureView({}, {}, m).distance(std::vector<TokenKey>{A}), 1.0);
  EXPECT_DOUBLE_EQ(SignatureView({}, {}, m).distance(std::vector<TokenKey>{}), 1.0);
  EXPECT_DOUBLE_EQ(SignatureView({A}, {0}, m).distance(std::vector<TokenKey>{A}), 1.0);
  EXPECT_DOUBLE_EQ(SignatureView().distance(std::vector<TokenKey>{A}), 1.0);
  SignatureOptions o;
  o.distance = m;
  Signature empty(o);
  EXPECT_DOUBLE_EQ(empty.distance(std::vector<TokenKey>{A}), 1.0);
  Signature from_nothing(o);
  from_nothing.update(std::vector<TokenKey>{});
  EXPECT_EQ(from_nothing.count(), 1);
  EXPECT_DOUBLE_EQ(from_nothing.distance(std::vector<TokenKey>{}), 1.0);
}

TEST_F(ThreeSequences, JsonRoundTrip) {
  const nlohmann::json j = sig.to_json(symbols);
  EXPECT_EQ(j.at("format"), "verbd.signature/1");
  EXPECT_EQ(j.at("count"), 3);
  EXPECT_EQ(j.at("next_uid"), 5);
  EXPECT_EQ(j.at("options").at("distance"), "original");
  ASSERT_EQ(j.at("tokens").size(), 5u);
  EXPECT_EQ(j.at("tokens")[0].at("p"), "(x 3)");
  EXPECT_EQ(j.at("tokens")[0].at("rel"), "during");
  EXPECT_EQ(j.at("tokens")[0].at("q"), "R(x,)");
  EXPECT_EQ(j.at("tokens")[1].at("weight"), 3);
  EXPECT_EQ(j.at("tokens")[0].at("uid"), 4);

  // Into the same table: an equal signature.
  auto same = Signature::from_json(j, symbols);
  ASSERT_TRUE(same.ok()) << same.error().describe();
  EXPECT_TRUE(*same == sig);
  // Through text, into a fresh table with other ids: the same JSON back, and
  // the same distances.
  SymbolTable other;
  other.intern("unrelated()");
  auto fresh = Signature::from_json(nlohmann::json::parse(j.dump()), other);
  ASSERT_TRUE(fresh.ok()) << fresh.error().describe();
  EXPECT_EQ(fresh->to_json(other), j);
  EXPECT_EQ(fresh->rows(), sig.rows());
  const TokenKey a2 =
      AllenToken{*other.find("P(x)"), AllenRelation::kBefore, *other.find("Q(x)")}.key();
  const TokenKey c2 =
      AllenToken{*other.find("Q(x)"), AllenRelation::kOverlaps, *other.find("R(x,)")}.key();
  EXPECT_DOUBLE_EQ(fresh->distance(std::vector<TokenKey>{a2, c2}), 1.0 - 5.0 / 7.0);
  // Options survive.
  SignatureOptions o;
  o.costs = {2, 3, 1};
  o.prune_every = 4;
  o.prune_weight = 1;
  o.test_fraction = 0.25;
  o.keep_rows = false;
  o.distance = SignatureDistance::kCosine;
  Signature s(o);
  s.update(std::vector<TokenKey>{A});
  auto back = Signature::from_json(s.to_json(symbols), symbols);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->options().costs.match_bonus, 2);
  EXPECT_EQ(back->options().costs.skip_signature_per_weight, 3);
  EXPECT_EQ(back->options().costs.skip_sequence, 1);
  EXPECT_EQ(back->options().prune_every, 4);
  EXPECT_EQ(back->options().prune_weight, 1);
  EXPECT_DOUBLE_EQ(back->options().test_fraction, 0.25);
  EXPECT_FALSE(back->options().keep_rows);
  EXPECT_EQ(back->options().distance, SignatureDistance::kCosine);
  // A stored signature without "distance" is read with the original measure.
  nlohmann::json old = s.to_json(symbols);
  old["options"].erase("distance");
  auto legacy = Signature::from_json(old, symbols);
  ASSERT_TRUE(legacy.ok());
  EXPECT_EQ(legacy->options().distance, SignatureDistance::kOriginal);
}

// The document the stored text must be: what nlohmann's dump() makes of the
// signature's members, built here the plain way as an oracle.
nlohmann::json document_of(const Signature& s, const SymbolTable& symbols) {
  nlohmann::json tokens = nlohmann::json::array();
  for (const Token& t : s.tokens()) {
    const AllenToken a = AllenToken::from_key(t.key);
    tokens.push_back({{"p", symbols.name(a.first)},
                      {"rel", allen_name(a.rel)},
                      {"q", symbols.name(a.second)},
                      {"weight", t.weight},
                      {"uid", t.uid}});
  }
  const SignatureOptions& o = s.options();
  return {{"format", "verbd.signature/1"},
          {"count", s.count()},
          {"next_uid", nlohmann::json::parse(s.to_json_text(symbols)).at("next_uid")},
          {"options",
           {{"match_bonus", o.costs.match_bonus},
            {"skip_signature_per_weight", o.costs.skip_signature_per_weight},
            {"skip_sequence", o.costs.skip_sequence},
            {"prune_every", o.prune_every},
            {"prune_weight", o.prune_weight},
            {"test_fraction", o.test_fraction},
            {"keep_rows", o.keep_rows},
            {"distance", signature_distance_name(o.distance)},
            {"contrast", o.contrast}}},
          {"tokens", std::move(tokens)},
          {"rows", s.rows()}};
}

TEST_F(ThreeSequences, AnUpdatePastItsMatchBoundLeavesTheSignatureAsItWas) {
  // D A B against D1 A3 B2 C2 D1 (the worked example's S3 once more): D
  // matches twice, A and B once: 4 pairs of equal tokens.
  const std::vector<TokenKey> s3{D, A, B};
  std::vector<TokenKey> keys;
  for (const Token& t : sig.tokens()) keys.push_back(t.key);
  ASSERT_EQ(alignment_matches(keys, s3), 4u);
  const Signature before = sig;
  EXPECT_FALSE(sig.update_within(s3, 3));
  EXPECT_TRUE(sig == before);
  EXPECT_EQ(sig.count(), 3);
  EXPECT_TRUE(sig.update_within(s3, 4));
  EXPECT_EQ(sig.count(), 4);
  // train_signature leaves out the same, and says which.
  std::vector<std::size_t> left_out;
  SymbolTable t;
  const RelationalTrace dense{{{"P(a)", 0, 10}, {"P(a)", 1, 11}, {"Q(a)", 2, 12}}, 12};
  const Signature trained = train_signature({dense, dense, dense}, t, 1, &left_out);
  EXPECT_EQ(trained.count(), 1);
  EXPECT_EQ(left_out, (std::vector<std::size_t>{1, 2}));
}

TEST_F(ThreeSequences, JsonTextIsTheDumpOfItsDocument) {
  EXPECT_EQ(sig.to_json_text(symbols), document_of(sig, symbols).dump());
  // Names that need escaping, and one not ASCII.
  SymbolTable odd;
  const TokenKey q = AllenToken{odd.intern("Say(\"hi\",x)"), AllenRelation::kMeets, odd.intern("Back\\slash(x)")}.key();
  const TokenKey u = AllenToken{odd.intern("Caf\xc3\xa9(x)"), AllenRelation::kEquals, odd.intern("Tab\t(x)")}.key();
  Signature s;
  s.update(std::vector<TokenKey>{q, u, q});
  s.update(std::vector<TokenKey>{u});
  EXPECT_EQ(s.to_json_text(odd), document_of(s, odd).dump());
  SymbolTable back_symbols;
  auto back = Signature::from_json_text(s.to_json_text(odd), back_symbols);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->to_json_text(back_symbols), s.to_json_text(odd));
}

TEST_F(ThreeSequences, JsonTextIsReadWhateverTheOrderOfItsMembers) {
  // The long members first, the numbers they are checked against last.
  const nlohmann::json j = sig.to_json(symbols);
  const std::string reordered = "{\"tokens\":" + j.at("tokens").dump() + ",\"rows\":" + j.at("rows").dump() +
                                ",\"options\":" + j.at("options").dump() + ",\"format\":\"verbd.signature/1\"" +
                                ",\"count\":3,\"next_uid\":5}";
  auto r = Signature::from_json_text(reordered, symbols);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_TRUE(*r == sig);
  // A uid at next_uid is found wherever next_uid comes.
  std::string bad = reordered;
  bad.replace(bad.find("\"next_uid\":5"), 12, "\"next_uid\":4");
  r = Signature::from_json_text(bad, symbols);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "tokens[0].uid");
}

TEST_F(ThreeSequences, JsonTextRefusesALongMemberGivenTwiceOrNotJson) {
  std::string text = sig.to_json_text(symbols);
  const std::string twice = text.substr(0, text.size() - 1) + ",\"tokens\":[]}";
  auto r = Signature::from_json_text(twice, symbols);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "tokens");
  EXPECT_THAT(r.error().message, HasSubstr("twice"));
  for (const std::string& cut : {text.substr(0, text.size() / 2), std::string("{\"tokens\":[{}"), std::string("")}) {
    r = Signature::from_json_text(cut, symbols);
    ASSERT_FALSE(r.ok()) << cut;
    EXPECT_THAT(r.error().message, HasSubstr("malformed")) << cut;
  }
  r = Signature::from_json_text("{\"format\":\"verbd.signature/1\",\"tokens\":[1]}", symbols);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.error().message, HasSubstr("tokens[0] must be an object"));
}

TEST_F(ThreeSequences, JsonErrors) {
  const nlohmann::json good = sig.to_json(symbols);
  auto expect_error = [&](const nlohmann::json& j, const std::string& where,
                          const std::string& what) {
    auto r = Signature::from_json(j, symbols);
    ASSERT_FALSE(r.ok()) << j.dump();
    EXPECT_EQ(r.error().where, where) << j.dump();
    EXPECT_THAT(r.error().message, HasSubstr(what)) << j.dump();
  };
  expect_error(nlohmann::json::array(), "format", "verbd.signature/1");
  expect_error(nlohmann::json(3), "format", "verbd.signature/1");
  nlohmann::json j = good;
  j["format"] = "verbd.signature/2";
  expect_error(j, "format", "verbd.signature/1");
  j = good;
  j.erase("options");
  expect_error(j, "", "malformed");
  j = good;
  j["tokens"][1]["rel"] = "after";
  expect_error(j, "tokens[1].rel", "unknown Allen relation");
  j = good;
  j["tokens"][2]["uid"] = 5;  // next_uid is 5
  expect_error(j, "tokens[2].uid", "next_uid");
  j = good;
  j["tokens"][0]["weight"] = "heavy";
  expect_error(j, "", "malformed");
  j = good;
  j["tokens"][0].erase("p");
  expect_error(j, "", "malformed");
  j = good;
  j["options"]["test_fraction"] = 50;  // a percent, not a fraction
  expect_error(j, "options.test_fraction", "fraction");
  j = good;
  j["options"]["distance"] = "euclid";
  expect_error(j, "options.distance", "cosine");
  j = good;
  j["rows"] = "none";
  expect_error(j, "", "malformed");
  j = good;
  j["count"] = "three";
  expect_error(j, "", "malformed");
}

}  // namespace
}  // namespace verbd

namespace verbd {
namespace {

TEST_F(ThreeSequences, MutatedJsonIsReadOrRejectedNeverCrashes) {
  // Every leaf of a valid signature replaced in turn by values of every
  // type: from_json returns a signature or an error, it never throws, and a
  // signature it returns can be used.
  const nlohmann::json good = sig.to_json(symbols);
  const std::vector<nlohmann::json> values = {nullptr,
                                              -1,
                                              0,
                                              7,
                                              4294967296.0,
                                              2.5,
                                              "x",
                                              "during",
                                              true,
                                              nlohmann::json::array(),
                                              nlohmann::json::object()};
  const nlohmann::json leaves = good.flatten();
  for (const auto& [path, _] : leaves.items()) {
    for (const auto& v : values) {
      nlohmann::json j = good;
      j[nlohmann::json::json_pointer(path)] = v;
      Result<Signature> r = Error{};
      ASSERT_NO_THROW(r = Signature::from_json(j, symbols)) << path << " = " << v.dump();
      if (r.ok()) {
        const double d = r->distance(std::vector<TokenKey>{A, B, C});
        EXPECT_GE(d, 0.0) << path << " = " << v.dump();
        EXPECT_LE(d, 1.0) << path << " = " << v.dump();
      } else {
        EXPECT_FALSE(r.error().message.empty());
      }
    }
  }
}

}  // namespace
}  // namespace verbd
