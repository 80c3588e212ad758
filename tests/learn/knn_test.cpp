// The k-NN baseline: the 1/d vote, d = 0 neighbours, ties, k larger than
// the training set, classification, JSON.
#include "core/learn/knn.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace verbd {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> order(const std::vector<ClassScore>& r) {
  std::vector<std::string> out;
  for (const auto& s : r) out.push_back(s.label);
  return out;
}
const ClassScore& score(const std::vector<ClassScore>& r, const std::string& label) {
  for (const auto& s : r) {
    if (s.label == label) return s;
  }
  static const ClassScore none{"?", -1, -1};
  ADD_FAILURE() << "no class " << label;
  return none;
}

const std::vector<std::string> kLabels = {"a", "b", "c"};

// The original vote: weight 1/d.
KnnOptions inverse(std::int32_t k) {
  return KnnOptions{k, KnnVote::kInverse};
}
const KnnOptions kInv10 = inverse(10);

TEST(KnnVote, Names) {
  EXPECT_EQ(knn_vote_name(KnnVote::kInverse), "inverse");
  EXPECT_EQ(knn_vote_name(KnnVote::kDudani), "dudani");
  EXPECT_EQ(parse_knn_vote("inverse"), std::optional<KnnVote>(KnnVote::kInverse));
  EXPECT_EQ(parse_knn_vote("dudani"), std::optional<KnnVote>(KnnVote::kDudani));
  EXPECT_EQ(parse_knn_vote("majority"), std::nullopt);
  EXPECT_EQ(KnnOptions{}.k, 10);
  EXPECT_EQ(KnnOptions{}.vote, KnnVote::kDudani);  // the documented default
}

TEST(KnnVote, WeightsByInverseDistance) {
  // a: 1/0.5 + 1/0.25 = 6, b: 1/0.5 = 2.
  const auto r = knn_vote({{"a", 0.5}, {"b", 0.5}, {"a", 0.25}}, kLabels, kInv10);
  EXPECT_EQ(order(r), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_DOUBLE_EQ(score(r, "a").votes, 6.0);
  EXPECT_DOUBLE_EQ(score(r, "a").nearest, 0.25);
  EXPECT_DOUBLE_EQ(score(r, "b").votes, 2.0);
  EXPECT_DOUBLE_EQ(score(r, "b").nearest, 0.5);
  // A class no neighbour has: votes 0, nearest 1.
  EXPECT_DOUBLE_EQ(score(r, "c").votes, 0.0);
  EXPECT_DOUBLE_EQ(score(r, "c").nearest, 1.0);
}

TEST(KnnVote, ManyFarBeatOneNear) {
  // b: three at 0.5 = 6 votes beat a: one at 0.2 = 5 votes.
  const auto r = knn_vote({{"a", 0.2}, {"b", 0.5}, {"b", 0.5}, {"b", 0.5}}, kLabels, kInv10);
  EXPECT_EQ(r.front().label, "b");
  EXPECT_DOUBLE_EQ(r[0].votes, 6.0);
  EXPECT_DOUBLE_EQ(r[1].votes, 5.0);
}

TEST(KnnVote, OnlyTheKNearestVote) {
  // k = 2 of a:0.2, b:0.5, b:0.5, b:0.5 -> a (5) and one b (2): a wins.
  const std::vector<Neighbour> n = {{"b", 0.5}, {"a", 0.2}, {"b", 0.5}, {"b", 0.5}};
  const auto r = knn_vote(n, kLabels, inverse(2));
  EXPECT_EQ(r.front().label, "a");
  EXPECT_DOUBLE_EQ(score(r, "a").votes, 5.0);
  EXPECT_DOUBLE_EQ(score(r, "b").votes, 2.0);
  // k = 1: the nearest alone.
  EXPECT_DOUBLE_EQ(knn_vote(n, kLabels, inverse(1)).front().votes, 5.0);
  // k = 4: all; b has 6.
  EXPECT_EQ(knn_vote(n, kLabels, inverse(4)).front().label, "b");
}

TEST(KnnVote, KLargerThanTheTrainingSet) {
  // k = 10 with 3 neighbours: all three vote.
  const auto r = knn_vote({{"a", 0.5}, {"b", 0.25}, {"c", 0.8}}, kLabels, kInv10);
  EXPECT_EQ(order(r), (std::vector<std::string>{"b", "a", "c"}));
  EXPECT_DOUBLE_EQ(score(r, "c").votes, 1.25);
}

TEST(KnnVote, ZeroDistanceNeighboursVoteAloneOneEach) {
  // a:0, b:0, b:0 among the nearest: only they vote, one vote each (no
  // division by zero); a:0.1 would give 10 but does not vote.
  const auto r =
      knn_vote({{"a", 0.1}, {"a", 0.0}, {"b", 0.0}, {"b", 0.0}, {"c", 0.5}}, kLabels, kInv10);
  EXPECT_EQ(order(r), (std::vector<std::string>{"b", "a", "c"}));
  EXPECT_DOUBLE_EQ(score(r, "b").votes, 2.0);
  EXPECT_DOUBLE_EQ(score(r, "a").votes, 1.0);
  EXPECT_DOUBLE_EQ(score(r, "c").votes, 0.0);
  EXPECT_DOUBLE_EQ(score(r, "a").nearest, 0.0);
  for (const auto& s : r) EXPECT_TRUE(std::isfinite(s.votes));
}

TEST(KnnVote, TiesOnVotesGoToTheNearestThenTheLabel) {
  // a: 2 + 2 = 4 (nearest 0.5), b: 4 (nearest 0.25): b first.
  const auto r = knn_vote({{"a", 0.5}, {"b", 0.25}, {"a", 0.5}}, kLabels, kInv10);
  EXPECT_EQ(order(r), (std::vector<std::string>{"b", "a", "c"}));
  EXPECT_DOUBLE_EQ(r[0].votes, r[1].votes);
  // Equal votes and nearest: by label.
  EXPECT_EQ(order(knn_vote({{"b", 0.5}, {"a", 0.5}}, kLabels, kInv10)),
            (std::vector<std::string>{"a", "b", "c"}));
  // Exact ties in d = 0 mode too.
  EXPECT_EQ(order(knn_vote({{"c", 0.0}, {"b", 0.0}}, kLabels, kInv10)),
            (std::vector<std::string>{"b", "c", "a"}));
}

TEST(KnnVote, TiesForTheKthPlaceGoToTheEarlierNeighbour) {
  // k = 2: a:0.1 and then b:0.5 or c:0.5 — b comes first, c is left out.
  const auto r = knn_vote({{"a", 0.1}, {"b", 0.5}, {"c", 0.5}}, kLabels, inverse(2));
  EXPECT_DOUBLE_EQ(score(r, "b").votes, 2.0);
  EXPECT_DOUBLE_EQ(score(r, "c").votes, 0.0);
  EXPECT_DOUBLE_EQ(score(r, "c").nearest, 0.5);  // still reported
  const auto swapped = knn_vote({{"a", 0.1}, {"c", 0.5}, {"b", 0.5}}, kLabels, inverse(2));
  EXPECT_DOUBLE_EQ(score(swapped, "c").votes, 2.0);
  EXPECT_DOUBLE_EQ(score(swapped, "b").votes, 0.0);
}

TEST(KnnVote, Dudani) {
  // k = 4 of a:0.2, b:0.5, b:0.5, b:0.6: d1 = 0.2, dk = 0.6; weight
  // (0.6 - d) / 0.4: a 1, each b at 0.5 gets 0.25, b at 0.6 gets 0 -> a 1,
  // b 0.5. (With 1/d, b would win: 2 + 2 + 1/0.6 > 5.)
  const std::vector<Neighbour> n = {{"a", 0.2}, {"b", 0.5}, {"b", 0.5}, {"b", 0.6}};
  const auto r = knn_vote(n, kLabels, KnnOptions{4, KnnVote::kDudani});
  EXPECT_EQ(r.front().label, "a");
  EXPECT_NEAR(score(r, "a").votes, 1.0, 1e-12);
  EXPECT_NEAR(score(r, "b").votes, 0.5, 1e-12);
  EXPECT_EQ(knn_vote(n, kLabels, inverse(4)).front().label, "b");
  // All k at the same distance: one vote each, a plain majority.
  const auto same =
      knn_vote({{"a", 0.5}, {"b", 0.5}, {"b", 0.5}}, kLabels, KnnOptions{10, KnnVote::kDudani});
  EXPECT_EQ(same.front().label, "b");
  EXPECT_DOUBLE_EQ(same[0].votes, 2.0);
  EXPECT_DOUBLE_EQ(same[1].votes, 1.0);
  // A neighbour at distance 0: weight 1, no division by zero; the k-th
  // (here the 2nd) gets 0.
  const auto zero =
      knn_vote({{"b", 0.5}, {"a", 0.0}, {"c", 0.9}}, kLabels, KnnOptions{2, KnnVote::kDudani});
  EXPECT_EQ(zero.front().label, "a");
  EXPECT_DOUBLE_EQ(score(zero, "a").votes, 1.0);
  EXPECT_DOUBLE_EQ(score(zero, "b").votes, 0.0);
  // Invariant to offset and scale: distances 0.9, 0.95, 0.97 rank as 0.0,
  // 0.5, 0.7 do.
  const auto near =
      knn_vote({{"a", 0.0}, {"b", 0.5}, {"a", 0.7}}, kLabels, KnnOptions{3, KnnVote::kDudani});
  const auto far =
      knn_vote({{"a", 0.9}, {"b", 0.95}, {"a", 0.97}}, kLabels, KnnOptions{3, KnnVote::kDudani});
  EXPECT_NEAR(score(near, "b").votes, score(far, "b").votes, 1e-9);
  EXPECT_NEAR(score(near, "a").votes, score(far, "a").votes, 1e-9);
}

TEST(KnnVote, NoNeighbours) {
  const auto r = knn_vote({}, kLabels, kInv10);
  EXPECT_EQ(order(r), kLabels);
  for (const auto& s : r) EXPECT_DOUBLE_EQ(s.votes, 0.0);
}

TEST(KnnModel, Classify) {
  KnnModel m(inverse(10));
  m.add("y", {5, 6, 7, 8});
  m.add("x", {1, 2, 3, 4});
  m.add("x", {1, 2, 3, 9});
  EXPECT_EQ(m.size(), 3u);
  EXPECT_EQ(m.labels(), (std::vector<std::string>{"x", "y"}));
  // Query 1 2 3 4: x#1 at distance 0 -> only it votes.
  auto r = m.classify(std::vector<TokenKey>{1, 2, 3, 4});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].label, "x");
  EXPECT_DOUBLE_EQ(r[0].votes, 1.0);
  EXPECT_DOUBLE_EQ(r[0].nearest, 0.0);
  EXPECT_DOUBLE_EQ(r[1].votes, 0.0);
  EXPECT_DOUBLE_EQ(r[1].nearest, 1.0);  // LCS 0 with 5 6 7 8
  // Query 1 2 5 6: LCS 2 with each of the three -> d = 1 - 4/8 = 0.5,
  // 2 votes each: x 4, y 2.
  r = m.classify(std::vector<TokenKey>{1, 2, 5, 6});
  EXPECT_EQ(r[0].label, "x");
  EXPECT_DOUBLE_EQ(r[0].votes, 4.0);
  EXPECT_DOUBLE_EQ(r[1].votes, 2.0);
  // Query 5 6 7 9 9: y LCS 3 -> 1 - 6/9 = 1/3 (3 votes); x#2 LCS 1 ->
  // 1 - 2/9 = 7/9 (9/7 votes); x#1 LCS 0 -> d 1 (1 vote). y wins.
  r = m.classify(std::vector<TokenKey>{5, 6, 7, 9, 9});
  EXPECT_EQ(r[0].label, "y");
  EXPECT_NEAR(r[0].votes, 3.0, 1e-12);
  EXPECT_NEAR(r[1].votes, 9.0 / 7.0 + 1.0, 1e-12);
  EXPECT_NEAR(r[1].nearest, 7.0 / 9.0, 1e-12);
}

TEST(KnnModel, KOne) {
  KnnModel m(inverse(1));
  m.add("x", {1, 2, 3, 4});
  m.add("x", {1, 2, 3, 5});
  m.add("y", {6, 7, 8, 4});
  // Query 6 7 4: y LCS 3 -> 1 - 6/7; x LCS 1 -> 1 - 2/7. Only y votes.
  const auto r = m.classify(std::vector<TokenKey>{6, 7, 4});
  EXPECT_EQ(r[0].label, "y");
  EXPECT_DOUBLE_EQ(r[1].votes, 0.0);
}

TEST(KnnModel, EmptyModelAndEmptyQuery) {
  KnnModel m;
  EXPECT_TRUE(m.classify(std::vector<TokenKey>{1}).empty());
  m.add("x", {});
  m.add("y", {1});
  // The empty query is at distance 0 from the empty training sequence.
  const auto r = m.classify(std::vector<TokenKey>{});
  EXPECT_EQ(r[0].label, "x");
  EXPECT_DOUBLE_EQ(r[0].nearest, 0.0);
}

class KnnJson : public ::testing::Test {
 protected:
  TokenKey tok(const char* p, AllenRelation r, const char* q) {
    return AllenToken{symbols.intern(p), r, symbols.intern(q)}.key();
  }
  SymbolTable symbols;
};

TEST_F(KnnJson, RoundTrip) {
  const TokenKey a = tok("P(x)", AllenRelation::kBefore, "Q(x,)");
  const TokenKey b = tok("(x 3)", AllenRelation::kMeets, "(y 4)");
  const TokenKey c = tok("Q(x,)", AllenRelation::kFinishesWith, "P(x)");
  KnnModel m(KnnOptions{3, KnnVote::kInverse});
  m.add("walk", {a, b, c});
  m.add("run", {c, a});
  const nlohmann::json j = m.to_json(symbols);
  EXPECT_EQ(j.at("format"), "verbd.knn/1");
  EXPECT_EQ(j.at("k"), 3);
  EXPECT_EQ(j.at("vote"), "inverse");
  EXPECT_EQ(j.at("sequences")[0].at("label"), "walk");
  EXPECT_EQ(j.at("sequences")[0].at("tokens")[1], "((x 3) meets (y 4))");

  SymbolTable other;
  other.intern("first()");
  auto back = KnnModel::from_json(nlohmann::json::parse(j.dump()), other);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->size(), 2u);
  EXPECT_EQ(back->labels(), (std::vector<std::string>{"run", "walk"}));
  EXPECT_EQ(back->to_json(other), j);
  // Classification agrees (query built in the other table).
  const TokenKey a2 =
      AllenToken{*other.find("P(x)"), AllenRelation::kBefore, *other.find("Q(x,)")}.key();
  const TokenKey c2 =
      AllenToken{*other.find("Q(x,)"), AllenRelation::kFinishesWith, *other.find("P(x)")}.key();
  const auto want = m.classify(std::vector<TokenKey>{c, a});
  const auto got = back->classify(std::vector<TokenKey>{c2, a2});
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].label, want[i].label);
    EXPECT_DOUBLE_EQ(got[i].votes, want[i].votes);
  }
  EXPECT_EQ(got[0].label, "run");
  // The vote survives; a stored model without "vote" is the original rule.
  KnnModel d(KnnOptions{5, KnnVote::kDudani});
  d.add("walk", {a});
  EXPECT_EQ(d.to_json(symbols).at("vote"), "dudani");
  EXPECT_EQ(KnnModel::from_json(d.to_json(symbols), symbols)->to_json(symbols), d.to_json(symbols));
  nlohmann::json old = j;
  old.erase("vote");
  auto legacy = KnnModel::from_json(old, symbols);
  ASSERT_TRUE(legacy.ok());
  EXPECT_EQ(legacy->to_json(symbols).at("vote"), "inverse");
}

TEST_F(KnnJson, Errors) {
  KnnModel m;
  m.add("walk",
        {tok("P(x)", AllenRelation::kBefore, "Q(x)"), tok("P(x)", AllenRelation::kMeets, "Q(x)")});
  const nlohmann::json good = m.to_json(symbols);
  auto expect_error = [&](const nlohmann::json& j, const std::string& where,
                          const std::string& what) {
    auto r = KnnModel::from_json(j, symbols);
    ASSERT_FALSE(r.ok()) << j.dump();
    EXPECT_EQ(r.error().where, where) << j.dump();
    EXPECT_THAT(r.error().message, HasSubstr(what)) << j.dump();
  };
  expect_error(nlohmann::json::array(), "format", "verbd.knn/1");
  nlohmann::json j = good;
  j["format"] = "verbd.signature/1";
  expect_error(j, "format", "verbd.knn/1");
  j = good;
  j["k"] = 0;
  expect_error(j, "k", "at least 1");
  j = good;
  j["vote"] = "majority";
  expect_error(j, "vote", "dudani");
  j = good;
  j.erase("k");
  expect_error(j, "", "malformed");
  j = good;
  j["sequences"][0]["tokens"][1] = "(P(x) after Q(x))";
  expect_error(j, "sequences[0].tokens[1]", "no Allen relation");
  j = good;
  j["sequences"][0]["tokens"][0] = 7;
  expect_error(j, "", "malformed");
  j = good;
  j["sequences"][0].erase("label");
  expect_error(j, "", "malformed");
}

}  // namespace
}  // namespace verbd

namespace verbd {
namespace {

TEST_F(KnnJson, MutatedJsonIsReadOrRejectedNeverCrashes) {
  KnnModel m(KnnOptions{2, KnnVote::kInverse});
  const TokenKey a = tok("P(x)", AllenRelation::kBefore, "Q(x)");
  m.add("walk", {a, tok("(x 3)", AllenRelation::kMeets, "Q(x)")});
  m.add("run", {a});
  const nlohmann::json good = m.to_json(symbols);
  const std::vector<nlohmann::json> values = {nullptr,
                                              -1,
                                              0,
                                              7,
                                              2.5,
                                              "x",
                                              "(a b)",
                                              "(a meets b)",
                                              true,
                                              nlohmann::json::array(),
                                              nlohmann::json::object()};
  const nlohmann::json leaves = good.flatten();
  for (const auto& [path, _] : leaves.items()) {
    for (const auto& v : values) {
      nlohmann::json j = good;
      j[nlohmann::json::json_pointer(path)] = v;
      Result<KnnModel> r = Error{};
      ASSERT_NO_THROW(r = KnnModel::from_json(j, symbols)) << path << " = " << v.dump();
      if (r.ok()) {
        EXPECT_NO_THROW(r->classify(std::vector<TokenKey>{a})) << path << " = " << v.dump();
      } else {
        EXPECT_FALSE(r.error().message.empty());
      }
    }
  }
}

}  // namespace
}  // namespace verbd
