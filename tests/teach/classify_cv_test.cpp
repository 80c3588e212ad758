// The classification experiment: stratified folds, option errors,
// determinism, the generated order data set (signatures separate what a
// bag of propositions cannot), and the authors' ww3d data when present.
#include "core/teach/classify_cv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "core/qual/lisp_reader.h"
#include "core/qual/random.h"
#include "core/teach/synthetic.h"

namespace verbd {
namespace {

using ::testing::HasSubstr;

// 10 of a, 7 of b, 3 of c, interleaved.
std::vector<std::string> labels_20() {
  std::vector<std::string> l;
  for (int i = 0; i < 10; ++i) l.push_back("a");
  for (int i = 0; i < 7; ++i) l.push_back("b");
  for (int i = 0; i < 3; ++i) l.push_back("c");
  std::vector<std::string> mixed;
  for (std::size_t i = 0; i < l.size(); ++i) mixed.push_back(l[(i * 7) % l.size()]);  // 7 ⟂ 20
  return mixed;
}

TEST(StratifiedFolds, BalancedAndStratified) {
  // 5 folds; classes dealt in name order, continuing the deal:
  //   a (10): deal 0..9   -> 2 per fold
  //   b (7):  deal 10..16 -> folds 0 1 2 3 4 0 1
  //   c (3):  deal 17..19 -> folds 2 3 4
  // Per fold: a 2 2 2 2 2, b 2 2 1 1 1, c 0 0 1 1 1: every fold holds 4.
  const auto labels = labels_20();
  const auto fold = stratified_folds(labels, 5, 1);
  ASSERT_EQ(fold.size(), labels.size());
  std::map<std::string, std::vector<int>> per_class;
  for (const char* c : {"a", "b", "c"}) per_class[c] = std::vector<int>(5, 0);
  std::vector<int> size(5, 0);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    ASSERT_GE(fold[i], 0);
    ASSERT_LT(fold[i], 5);
    ++per_class[labels[i]][static_cast<std::size_t>(fold[i])];
    ++size[static_cast<std::size_t>(fold[i])];
  }
  EXPECT_EQ(size, (std::vector<int>{4, 4, 4, 4, 4}));
  EXPECT_EQ(per_class["a"], (std::vector<int>{2, 2, 2, 2, 2}));
  EXPECT_EQ(per_class["b"], (std::vector<int>{2, 2, 1, 1, 1}));
  EXPECT_EQ(per_class["c"], (std::vector<int>{0, 0, 1, 1, 1}));
}

TEST(StratifiedFolds, UnevenSizesDifferByAtMostOne) {
  std::vector<std::string> labels;
  for (int i = 0; i < 23; ++i) labels.push_back(i % 3 == 0 ? "x" : "y");
  const auto fold = stratified_folds(labels, 4, 9);
  std::vector<int> size(4, 0);
  for (auto f : fold) ++size[static_cast<std::size_t>(f)];
  EXPECT_LE(
      *std::max_element(size.begin(), size.end()) - *std::min_element(size.begin(), size.end()), 1);
  EXPECT_EQ(size[0] + size[1] + size[2] + size[3], 23);
}

TEST(StratifiedFolds, DeterministicForASeed) {
  const auto labels = labels_20();
  EXPECT_EQ(stratified_folds(labels, 5, 42), stratified_folds(labels, 5, 42));
  EXPECT_NE(stratified_folds(labels, 5, 42), stratified_folds(labels, 5, 43));
  EXPECT_EQ(shuffled_by_class(labels, 7), shuffled_by_class(labels, 7));
  EXPECT_NE(shuffled_by_class(labels, 7), shuffled_by_class(labels, 8));
}

TEST(StratifiedFolds, ShuffledByClassIsAPermutationGroupedByClass) {
  const auto labels = labels_20();
  const auto order = shuffled_by_class(labels, 3);
  ASSERT_EQ(order.size(), labels.size());
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], i);
  // Classes in name order: 10 a, then 7 b, then 3 c.
  for (std::size_t i = 0; i < order.size(); ++i) {
    EXPECT_EQ(labels[order[i]], i < 10 ? "a" : i < 17 ? "b" : "c") << i;
  }
}

TEST(Rng, SameSeedSameNumbers) {
  Rng a(5), b(5), c(6);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.below(10);
    EXPECT_EQ(x, b.below(10));
    EXPECT_LT(x, 10u);
    const auto y = a.between(-3, 3);
    EXPECT_EQ(y, b.between(-3, 3));
    EXPECT_GE(y, -3);
    EXPECT_LE(y, 3);
    const double u = a.uniform();
    EXPECT_EQ(u, b.uniform());
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  EXPECT_NE(Rng(5).next(), c.next());
}

Dataset small_order(SymbolTable& t, std::uint64_t seed = 1) {
  OrderDatasetOptions o;
  o.classes = 3;
  o.per_class = 8;
  o.seed = seed;
  return make_order_dataset(t, o);
}

TEST(ClassifyCv, OptionErrors) {
  SymbolTable t;
  const Dataset d = small_order(t);
  auto expect_error = [&](const CvOptions& o, const std::string& where, const std::string& what) {
    auto r = classify_cv(d, t, o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().where, where);
    EXPECT_THAT(r.error().message, HasSubstr(what));
  };
  CvOptions o;
  o.folds = 1;
  expect_error(o, "folds", "at least 2");
  o.folds = 0;
  expect_error(o, "folds", "at least 2");
  o.folds = -3;
  expect_error(o, "folds", "at least 2");
  o.folds = 25;  // 24 episodes
  expect_error(o, "folds", "more folds");
  o = CvOptions{};
  o.methods = {"signature", "svm"};
  expect_error(o, "method", "unknown method 'svm'");
  o.methods = {};
  expect_error(o, "method", "no method");
  o = CvOptions{};
  o.sequence.window = -1;
  expect_error(o, "window", ">= 0");
  o = CvOptions{};
  o.knn.k = 0;
  expect_error(o, "k", "at least 1");
  // An episode whose label is not among the classes.
  Dataset bad = d;
  bad.episodes[3].label = "nope";
  auto r = classify_cv(bad, t, CvOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().where, "episodes[3]");
}

void expect_same(const CvReport& a, const CvReport& b) {
  ASSERT_EQ(a.methods.size(), b.methods.size());
  EXPECT_EQ(a.classes, b.classes);
  EXPECT_EQ(a.mean_tokens, b.mean_tokens);
  for (std::size_t m = 0; m < a.methods.size(); ++m) {
    const auto &x = a.methods[m], &y = b.methods[m];
    EXPECT_EQ(x.method, y.method);
    EXPECT_EQ(x.accuracy, y.accuracy);
    EXPECT_EQ(x.std, y.std);
    EXPECT_EQ(x.fold_accuracy, y.fold_accuracy);
    EXPECT_EQ(x.confusion, y.confusion);
    ASSERT_EQ(x.misclassified.size(), y.misclassified.size());
    for (std::size_t i = 0; i < x.misclassified.size(); ++i) {
      EXPECT_EQ(x.misclassified[i].id, y.misclassified[i].id);
      EXPECT_EQ(x.misclassified[i].predicted, y.misclassified[i].predicted);
    }
  }
}

TEST(ClassifyCv, DeterministicAndIndependentOfThreads) {
  SymbolTable t;
  OrderDatasetOptions g;
  g.classes = 3;
  g.per_class = 10;
  g.noise = 6;  // noisy enough that some episodes are misclassified
  const Dataset d = make_order_dataset(t, g);
  CvOptions o;
  o.folds = 5;
  o.seed = 3;
  o.threads = 1;
  auto one = classify_cv(d, t, o);
  ASSERT_TRUE(one.ok()) << one.error().describe();
  auto again = classify_cv(d, t, o);
  ASSERT_TRUE(again.ok());
  expect_same(*one, *again);
  o.threads = 2;
  auto two = classify_cv(d, t, o);
  ASSERT_TRUE(two.ok());
  expect_same(*one, *two);
  o.threads = 7;  // more threads than cores
  auto seven = classify_cv(d, t, o);
  ASSERT_TRUE(seven.ok());
  expect_same(*one, *seven);
}

TEST(ClassifyCv, ReportIsConsistent) {
  SymbolTable t;
  const Dataset d = small_order(t);
  CvOptions o;
  o.folds = 4;
  auto r = classify_cv(d, t, o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->dataset, "generated-order");
  EXPECT_EQ(r->classes, (std::vector<std::string>{"order0", "order1", "order2"}));
  EXPECT_EQ(r->instances, 24);
  EXPECT_EQ(r->folds, 4);
  EXPECT_GT(r->mean_tokens, 0.0);
  ASSERT_EQ(r->methods.size(), 2u);
  EXPECT_EQ(r->methods[0].method, "signature");
  EXPECT_EQ(r->methods[1].method, "knn");
  for (const auto& m : r->methods) {
    ASSERT_EQ(m.fold_accuracy.size(), 4u);
    double sum = 0;
    for (double a : m.fold_accuracy) sum += a;
    EXPECT_NEAR(m.accuracy, sum / 4, 1e-12);
    EXPECT_GE(m.std, 0.0);
    EXPECT_GE(m.seconds, 0.0);
    // The confusion matrix counts every episode once; 8 per class; its
    // off-diagonal total is the number of misclassified episodes.
    int total = 0, wrong = 0;
    ASSERT_EQ(m.confusion.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      int row = 0;
      for (std::size_t j = 0; j < 3; ++j) {
        row += m.confusion[i][j];
        if (i != j) wrong += m.confusion[i][j];
      }
      EXPECT_EQ(row, 8);
      total += row;
    }
    EXPECT_EQ(total, 24);
    EXPECT_EQ(static_cast<std::size_t>(wrong), m.misclassified.size());
  }
  // One method only.
  o.methods = {"knn"};
  auto k = classify_cv(d, t, o);
  ASSERT_TRUE(k.ok());
  ASSERT_EQ(k->methods.size(), 1u);
  EXPECT_EQ(k->methods[0].method, "knn");
  // JSON and text.
  const nlohmann::json j = to_json(*r);
  EXPECT_EQ(j.at("instances"), 24);
  EXPECT_EQ(j.at("folds"), 4);
  EXPECT_EQ(j.at("classes").size(), 3u);
  EXPECT_TRUE(j.at("methods").contains("signature"));
  EXPECT_TRUE(j.at("methods").at("knn").contains("accuracy"));
  EXPECT_TRUE(j.at("methods").at("knn").contains("std"));
  EXPECT_TRUE(j.at("methods").at("knn").contains("seconds"));
  const std::string text = to_text(*r);
  EXPECT_THAT(text, HasSubstr("signature"));
  EXPECT_THAT(text, HasSubstr("order2"));
}

TEST(ClassifyCv, AgreesWithAHandRunCrossValidation) {
  // The same experiment spelled out with the public pieces: folds from
  // stratified_folds, training in shuffled_by_class order, a Signature and
  // a KnnModel per fold, nearest signature (ties to the first class) and
  // the top of the k-NN ranking.
  SymbolTable t;
  OrderDatasetOptions g;
  g.classes = 3;
  g.per_class = 9;
  g.noise = 5;
  const Dataset d = make_order_dataset(t, g);
  CvOptions o;
  o.folds = 3;
  o.seed = 5;
  auto r = classify_cv(d, t, o);
  ASSERT_TRUE(r.ok()) << r.error().describe();

  std::vector<std::string> labels;
  std::vector<std::vector<TokenKey>> seqs, knn_seqs;
  for (const auto& e : d.episodes) {
    labels.push_back(e.label);
    seqs.push_back(make_sequence(e.fluents, t, o.sequence).tokens);
    knn_seqs.push_back(make_sequence(e.fluents, t, o.knn_sequence).tokens);
  }
  const auto fold = stratified_folds(labels, o.folds, o.seed);
  const auto order = shuffled_by_class(labels, o.seed);
  const auto& classes = r->classes;
  auto index_of = [&](const std::string& l) {
    return static_cast<std::size_t>(std::find(classes.begin(), classes.end(), l) - classes.begin());
  };
  std::vector<std::vector<std::int32_t>> sig_conf(3, std::vector<std::int32_t>(3, 0)),
      knn_conf = sig_conf;
  for (std::int32_t f = 0; f < o.folds; ++f) {
    std::vector<Signature> sigs(classes.size(), Signature(o.signature));
    KnnModel knn(o.knn);
    for (std::size_t e : order) {
      if (fold[e] == f) continue;
      sigs[index_of(labels[e])].update(seqs[e]);
      knn.add(labels[e], knn_seqs[e]);
    }
    for (std::size_t e : order) {
      if (fold[e] != f) continue;
      std::size_t best = 0;
      double best_d = 2.0;
      for (std::size_t c = 0; c < sigs.size(); ++c) {
        const double dist = sigs[c].distance(seqs[e]);
        if (dist < best_d) best_d = dist, best = c;
      }
      ++sig_conf[index_of(labels[e])][best];
      ++knn_conf[index_of(labels[e])][index_of(knn.classify(knn_seqs[e]).front().label)];
    }
  }
  ASSERT_EQ(r->methods.size(), 2u);
  EXPECT_EQ(r->methods[0].confusion, sig_conf);
  EXPECT_EQ(r->methods[1].confusion, knn_conf);
}

// ---- The order data set -------------------------------------------------

std::vector<std::string> bag(const Episode& e, const SymbolTable& t) {
  std::vector<std::string> out;
  for (const auto& f : e.fluents) out.push_back(t.name(f.prop));
  std::sort(out.begin(), out.end());
  return out;
}

TEST(OrderDataset, Shape) {
  SymbolTable t;
  const Dataset d = make_order_dataset(t, OrderDatasetOptions{});  // 4 x 20, 6 props, noise 2
  EXPECT_EQ(d.classes, (std::vector<std::string>{"order0", "order1", "order2", "order3"}));
  ASSERT_EQ(d.episodes.size(), 80u);
  for (const auto& e : d.episodes) {
    EXPECT_EQ(e.fluents.size(), 6u + 2u);
    EXPECT_TRUE(validate_fluents(e.fluents).ok());
    EXPECT_EQ(e.length, trace_length(e.fluents));
  }
  // Deterministic for a seed.
  SymbolTable t2;
  const Dataset again = make_order_dataset(t2, OrderDatasetOptions{});
  for (std::size_t i = 0; i < d.episodes.size(); ++i) {
    EXPECT_EQ(d.episodes[i].fluents, again.episodes[i].fluents);
  }
}

// Signatures with every default option (test-time pruning at 0.5, periodic
// pruning, cosine distance). The generator keeps each consecutive pair of
// propositions in the relation `before` (a gap of 1-3 steps), so the order
// survives pruning.
CvOptions order_cv() {
  CvOptions cv;
  cv.methods = {"signature"};
  return cv;
}

TEST(OrderDataset, EveryClassHasTheSameBagOfPropositions) {
  // Without noise every episode of every class holds each of the 8
  // propositions exactly once: any model of the multiset of propositions
  // (counts, presence, ...) sees 80 identical inputs, gives one answer for
  // all of them and is right on at most one class: 20 of 80 = 25 %.
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    SymbolTable t;
    OrderDatasetOptions o;
    o.propositions = 8;
    o.noise = 0;
    o.seed = seed;
    const Dataset d = make_order_dataset(t, o);
    ASSERT_EQ(d.episodes.size(), 80u);
    const auto reference = bag(d.episodes.front(), t);
    EXPECT_EQ(reference, (std::vector<std::string>{"P0(a,b)", "P1(a,b)", "P2(a,b)", "P3(a,b)",
                                                   "P4(a,b)", "P5(a,b)", "P6(a,b)", "P7(a,b)"}));
    for (const auto& e : d.episodes) EXPECT_EQ(bag(e, t), reference) << e.id;
    // A bag-of-propositions classifier, leave-one-out 1-NN over the
    // proposition counts (L1), ties to the earlier episode: every distance
    // is 0, so each episode takes the label of the first other episode,
    // order0, and exactly the 20 episodes of order0 are right.
    auto counts = [&](const Episode& e) {
      std::vector<int> c(t.size(), 0);
      for (const auto& f : e.fluents) ++c[f.prop];
      return c;
    };
    std::size_t right = 0;
    for (std::size_t i = 0; i < d.episodes.size(); ++i) {
      const auto ci = counts(d.episodes[i]);
      int best = -1;
      std::size_t best_j = 0;
      for (std::size_t j = 0; j < d.episodes.size(); ++j) {
        if (j == i) continue;
        const auto cj = counts(d.episodes[j]);
        int dist = 0;
        for (std::size_t p = 0; p < ci.size(); ++p) dist += std::abs(ci[p] - cj[p]);
        if (best < 0 || dist < best) best = dist, best_j = j;
      }
      EXPECT_EQ(best, 0);
      right += d.episodes[best_j].label == d.episodes[i].label;
    }
    EXPECT_EQ(right, 20u);  // 25 %: chance

    // The classes do differ in order: sorted by start, one sequence of
    // propositions per class.
    std::set<std::vector<std::string>> orders;
    for (const auto& e : d.episodes) {
      auto fl = e.fluents;
      std::sort(fl.begin(), fl.end(),
                [](const Fluent& a, const Fluent& b) { return a.start < b.start; });
      std::vector<std::string> names;
      for (const auto& f : fl) names.push_back(t.name(f.prop));
      orders.insert(names);
    }
    EXPECT_EQ(orders.size(), 4u);

    // Signatures separate them.
    auto r = classify_cv(d, t, order_cv());
    ASSERT_TRUE(r.ok()) << r.error().describe();
    EXPECT_GE(r->methods[0].accuracy, 0.95) << "seed " << seed << "\n" << to_text(*r);
  }
}

TEST(OrderDataset, SignaturesSeparateTheClassesDespiteNoise) {
  // Two noise fluents per episode (random propositions at random times).
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    SymbolTable t;
    OrderDatasetOptions o;
    o.propositions = 8;
    o.seed = seed;
    const Dataset d = make_order_dataset(t, o);
    for (auto distance : {SignatureDistance::kOriginal, SignatureDistance::kCosine}) {
      CvOptions cv = order_cv();
      cv.signature.distance = distance;
      auto r = classify_cv(d, t, cv);
      ASSERT_TRUE(r.ok()) << r.error().describe();
      EXPECT_GE(r->methods[0].accuracy, 0.95)
          << "seed " << seed << ", " << signature_distance_name(distance) << "\n"
          << to_text(*r);
    }
  }
}

// ---- The authors' data ---------------------------------------------------

TEST(Ww3d, ClassifyCvOnTheAuthorsData) {
  const std::string dir = std::string(VERBD_SHARED_DATA) + "/kerr/ww3d";
  if (!std::filesystem::is_directory(dir)) {
    GTEST_SKIP() << "the authors' ww3d data is not at " << dir
                 << " (set VERBD_SHARED_DATA at configure time to the folder holding kerr/ww3d)";
  }
  SymbolTable t;
  auto d = read_kerr_dir(dir, t);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  EXPECT_EQ(d->episodes.size(), 157u);
  EXPECT_EQ(d->classes, (std::vector<std::string>{"approach", "jump-on", "jump-over", "left",
                                                  "push", "right"}));
  CvOptions o;  // 10 folds, seed 1, both methods
  auto r = classify_cv(*d, t, o);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(r->instances, 157);
  EXPECT_EQ(r->classes.size(), 6u);
  EXPECT_EQ(r->folds, 10);
  ASSERT_EQ(r->methods.size(), 2u);
  for (const auto& m : r->methods) {
    EXPECT_GT(m.accuracy, 0.9) << m.method << "\n" << to_text(*r);
    EXPECT_LE(m.accuracy, 1.0);
    EXPECT_EQ(m.fold_accuracy.size(), 10u);
  }
}

}  // namespace
}  // namespace verbd

// ---- The pursuit data set ------------------------------------------------

namespace verbd {
namespace {

TEST(PursuitDataset, FourTilingLevelTracksPerEpisodeAndFleeIsChaseWithTheAgentsExchanged) {
  SymbolTable t;
  PursuitDatasetOptions o;
  o.per_class = 6;
  o.steps = 120;
  const Dataset d = make_pursuit_dataset(t, o);
  EXPECT_EQ(d.classes, (std::vector<std::string>{"chase", "flee"}));
  ASSERT_EQ(d.episodes.size(), 12u);
  for (const auto& e : d.episodes) {
    EXPECT_EQ(e.length, o.steps);
    EXPECT_TRUE(validate_fluents(e.fluents).ok()) << e.id;
    // Each of x(agent1), y(agent1), x(agent2), y(agent2) tiles [0, steps)
    // with back-to-back levels in [0, levels).
    std::map<std::string, std::int32_t> covered;
    for (const auto& f : e.fluents) {
      const std::string name = t.name(f.prop);
      const auto eq = name.find('=');
      ASSERT_NE(eq, std::string::npos) << name;
      const int level = std::stoi(name.substr(eq + 1));
      EXPECT_GE(level, 0);
      EXPECT_LT(level, o.levels);
      EXPECT_EQ(f.start, covered[name.substr(0, eq)]) << e.id << " " << name;
      covered[name.substr(0, eq)] = f.end;
    }
    ASSERT_EQ(covered.size(), 4u) << e.id;
    for (const auto& [axis, end] : covered) EXPECT_EQ(end, o.steps) << axis;
  }
  // Flee's episode k is chase's with agent1 and agent2 exchanged.
  auto swapped = [&](const Episode& e) {
    std::vector<std::tuple<std::string, std::int32_t, std::int32_t>> out;
    for (const auto& f : e.fluents) {
      std::string name = t.name(f.prop);
      const auto at = name.find("agent");
      name[at + 5] = name[at + 5] == '1' ? '2' : '1';
      out.emplace_back(name, f.start, f.end);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  auto named = [&](const Episode& e) {
    std::vector<std::tuple<std::string, std::int32_t, std::int32_t>> out;
    for (const auto& f : e.fluents) out.emplace_back(t.name(f.prop), f.start, f.end);
    std::sort(out.begin(), out.end());
    return out;
  };
  for (std::int32_t k = 0; k < o.per_class; ++k) {
    const Episode& chase = d.episodes[static_cast<std::size_t>(k)];
    const Episode& flee = d.episodes[static_cast<std::size_t>(o.per_class + k)];
    ASSERT_EQ(chase.label, "chase");
    ASSERT_EQ(flee.label, "flee");
    EXPECT_EQ(swapped(chase), named(flee)) << k;
    EXPECT_NE(named(chase), named(flee)) << k;
  }
  const Dataset again = make_pursuit_dataset(t, o);
  ASSERT_EQ(again.episodes.size(), d.episodes.size());
  for (std::size_t i = 0; i < d.episodes.size(); ++i) {
    EXPECT_EQ(again.episodes[i].fluents, d.episodes[i].fluents) << "deterministic for a seed";
  }
}

}  // namespace
}  // namespace verbd
