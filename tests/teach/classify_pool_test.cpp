// The pool form of classify-cv: the authors' figures read from a NOTICE, the
// folders that are data sets, the mean rank of grid settings, and a sweep
// that scores each setting exactly as a run with that setting would.
#include "core/teach/classify_pool.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "core/teach/synthetic.h"

namespace verbd {
namespace {

TEST(ReferenceFigures, ReadsTheJavaParagraphOfTheNotice) {
  // The shape of ../shared/data/NOTICE.md: wrapped prose, a list item.
  const std::string notice =
      "- `teacher/` nothing here 12.00 / 13.00 %\n"
      "- More sets. The authors' own Java (their CAVE code, 10-fold, run on this kind of machine)\n"
      "  reached, k-NN / signature with test-time pruning 0.5: ecg 84.00 / 69.43 %, wafer 97.66 / 87.53 %,\n"
      "  ww3d 95.68 / 98.12 %, handwriting-wes 97.76 /\n  97.95 %; on vowels it did not finish\n"
      "  a single fold in 22 minutes.\n"
      "- `teacher/ww2d/*.yaml` — 1.00 / 2.00 % not Java's\n";
  const auto f = parse_reference_figures(notice);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_DOUBLE_EQ(*f.at("ecg").knn, 84.00);
  EXPECT_DOUBLE_EQ(*f.at("ecg").signature, 69.43);
  EXPECT_DOUBLE_EQ(*f.at("wafer").signature, 87.53);
  EXPECT_DOUBLE_EQ(*f.at("ww3d").knn, 95.68);
  EXPECT_DOUBLE_EQ(*f.at("handwriting-wes").signature, 97.95);
  EXPECT_FALSE(f.at("vowels").knn.has_value());
  EXPECT_EQ(f.at("vowels").note, "did not finish a single fold in 22 minutes");
}

TEST(ReferenceFigures, SignatureFirstIsReadInThatOrderAndNoJavaIsNothing) {
  const auto f = parse_reference_figures("The Java code reached, signature / k-NN: ecg 70 / 80 %.");
  EXPECT_DOUBLE_EQ(*f.at("ecg").signature, 70);
  EXPECT_DOUBLE_EQ(*f.at("ecg").knn, 80);
  EXPECT_TRUE(parse_reference_figures("ecg 70 / 80 %").empty());
}

TEST(ReferenceFigures, TheSharedNoticeNamesTheFourSets) {
  const std::string kerr = std::string(VERBD_SHARED_DATA) + "/kerr";
  if (!std::filesystem::is_directory(kerr)) GTEST_SKIP() << "no shared data at " << kerr;
  const auto f = read_reference_figures(kerr + "/");
  for (const char* set : {"ecg", "wafer", "ww3d", "handwriting-wes"}) {
    ASSERT_TRUE(f.count(set)) << set;
    EXPECT_TRUE(f.at(set).knn && f.at(set).signature) << set;
  }
}

TEST(ListPool, TheSubfoldersThatHoldLispFilesInNameOrder) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("verbd-pool-" + std::to_string(::getpid()));
  fs::create_directories(dir / "b-set");
  fs::create_directories(dir / "a-set");
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "b-set" / "x.lisp") << "";
  std::ofstream(dir / "a-set" / "y.lisp") << "";
  std::ofstream(dir / "empty" / "notes.txt") << "";
  const auto sets = list_pool(dir.string());
  ASSERT_TRUE(sets.ok()) << sets.error().describe();
  EXPECT_EQ(*sets, (std::vector<std::string>{"a-set", "b-set"}));
  EXPECT_TRUE(holds_data_set((dir / "a-set").string()));
  EXPECT_FALSE(holds_data_set(dir.string()));
  EXPECT_FALSE(list_pool((dir / "empty").string()).ok());
  EXPECT_FALSE(list_pool((dir / "missing").string()).ok());
  fs::remove_all(dir);
}

PoolCell cell(const std::string& set, const std::string& method, std::vector<double> accuracy) {
  PoolCell c;
  c.set = set;
  c.method = method;
  c.finished = true;
  for (std::size_t i = 0; i < accuracy.size(); ++i) {
    c.sweep.push_back({"s" + std::to_string(i), accuracy[i], 0});
  }
  return c;
}

TEST(MeanRanks, TiesShareTheirRanksAndUnfinishedSetsAreLeftOut) {
  // Set x: s0 0.9, s1 0.8, s2 0.8 -> ranks 1, 2.5, 2.5.
  // Set y: s0 0.5, s1 0.7, s2 0.6 -> ranks 3, 1, 2.
  // Means: s0 2, s1 1.75, s2 2.25.
  std::vector<PoolCell> cells = {cell("x", "knn", {0.9, 0.8, 0.8}), cell("y", "knn", {0.5, 0.7, 0.6}),
                                 cell("z", "knn", {0.0, 1.0, 1.0}), cell("x", "signature", {0.1})};
  cells[2].finished = false;
  cells[2].sweep.clear();
  const auto r = mean_ranks(cells, "knn");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].setting, "s1");
  EXPECT_DOUBLE_EQ(r[0].mean_rank, 1.75);
  EXPECT_EQ(r[1].setting, "s0");
  EXPECT_DOUBLE_EQ(r[1].mean_rank, 2.0);
  EXPECT_EQ(r[2].setting, "s2");
  EXPECT_DOUBLE_EQ(r[2].mean_rank, 2.25);
  EXPECT_EQ(r[0].sets, 2);
  EXPECT_DOUBLE_EQ(r[1].mean_accuracy, 0.7);
}

TEST(MeanRanks, ASettingThatDidNotFinishOnASetRanksLastThere) {
  // Set x: s0 0.9, s1 0.8 -> 1, 2. Set y: s0 missing, s1 0.5, s2 0.4 -> s1 1, s2 2, s0 3.
  // Set x lacks s2 -> s2 3 there. Means: s0 2, s1 1.5, s2 2.5.
  std::vector<PoolCell> cells = {cell("x", "knn", {0.9, 0.8}), cell("y", "knn", {0.0, 0.5, 0.4})};
  cells[1].sweep.erase(cells[1].sweep.begin());
  const auto r = mean_ranks(cells, "knn");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].setting, "s1");
  EXPECT_DOUBLE_EQ(r[0].mean_rank, 1.5);
  EXPECT_EQ(r[1].setting, "s0");
  EXPECT_DOUBLE_EQ(r[1].mean_rank, 2.0);
  EXPECT_EQ(r[1].unfinished, 1);
  EXPECT_EQ(r[1].sets, 1);
  EXPECT_DOUBLE_EQ(r[1].mean_accuracy, 0.9);
  EXPECT_EQ(r[2].setting, "s2");
  EXPECT_DOUBLE_EQ(r[2].mean_rank, 2.5);
}

TEST(ClassifyCvSweep, EverySettingScoresAsARunWithThatSetting) {
  SymbolTable t;
  OrderDatasetOptions g;
  g.classes = 3;
  g.per_class = 8;
  g.noise = 6;
  const Dataset d = make_order_dataset(t, g);
  CvOptions o;
  o.folds = 4;
  o.seed = 3;
  o.sweep = true;
  const auto swept = classify_cv(d, t, o);
  ASSERT_TRUE(swept.ok()) << swept.error().describe();
  const auto knn_grid = knn_sweep_grid();
  const auto sig_grid = signature_sweep_grid(o.signature);
  ASSERT_EQ(swept->methods[0].sweep.size(), sig_grid.size());
  ASSERT_EQ(swept->methods[1].sweep.size(), knn_grid.size());
  bool some_differ = false;
  for (std::size_t i = 0; i < sig_grid.size(); ++i) {
    CvOptions one = o;
    one.sweep = false;
    one.methods = {"signature"};
    one.signature = sig_grid[i];
    const auto r = classify_cv(d, t, one);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(swept->methods[0].sweep[i].setting, setting_name(sig_grid[i]));
    EXPECT_DOUBLE_EQ(swept->methods[0].sweep[i].accuracy, r->methods[0].accuracy) << i;
    some_differ = some_differ || r->methods[0].accuracy != swept->methods[0].accuracy;
  }
  for (std::size_t i = 0; i < knn_grid.size(); ++i) {
    CvOptions one = o;
    one.sweep = false;
    one.methods = {"knn"};
    one.knn = knn_grid[i];
    const auto r = classify_cv(d, t, one);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(swept->methods[1].sweep[i].setting, setting_name(knn_grid[i]));
    EXPECT_DOUBLE_EQ(swept->methods[1].sweep[i].accuracy, r->methods[0].accuracy) << i;
    some_differ = some_differ || r->methods[0].accuracy != swept->methods[1].accuracy;
  }
  EXPECT_TRUE(some_differ) << "the grid should not be degenerate on this set";
  // The run's own figures are those of the setting asked for.
  CvOptions plain = o;
  plain.sweep = false;
  const auto r = classify_cv(d, t, plain);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->methods[0].confusion, swept->methods[0].confusion);
  EXPECT_EQ(r->methods[1].confusion, swept->methods[1].confusion);
  EXPECT_TRUE(r->methods[0].sweep.empty());
}

TEST(ClassifyCvTune, EachFoldsChoiceIgnoresItsTestFoldAndItsFiguresAreThatSettings) {
  SymbolTable t;
  OrderDatasetOptions g;
  g.classes = 3;
  g.per_class = 10;
  g.noise = 6;
  Dataset d = make_order_dataset(t, g);
  CvOptions o;
  o.folds = 3;
  o.seed = 2;
  o.tune = true;
  const auto tuned = classify_cv(d, t, o);
  ASSERT_TRUE(tuned.ok()) << tuned.error().describe();
  for (const auto& m : tuned->methods) ASSERT_EQ(m.tuned.size(), 3u) << m.method;

  // Each fold's accuracy is that of its chosen setting run plainly.
  for (std::size_t mi = 0; mi < 2; ++mi) {
    const auto& m = tuned->methods[mi];
    for (std::size_t f = 0; f < 3; ++f) {
      CvOptions one = o;
      one.tune = false;
      one.methods = {m.method};
      bool found = false;
      for (const auto& k : knn_sweep_grid()) {
        if (mi == 1 && setting_name(k) == m.tuned[f]) one.knn = k, found = true;
      }
      for (const auto& s : signature_sweep_grid(o.signature)) {
        if (mi == 0 && setting_name(s) == m.tuned[f]) one.signature = s, found = true;
      }
      if (m.tuned[f] == (mi == 0 ? setting_name(o.signature) : setting_name(o.knn))) found = true;
      ASSERT_TRUE(found) << m.tuned[f];
      const auto r = classify_cv(d, t, one);
      ASSERT_TRUE(r.ok());
      EXPECT_DOUBLE_EQ(m.fold_accuracy[f], r->methods[0].fold_accuracy[f]) << m.method << " " << f;
    }
  }

  // Spoil fold 0's test episodes: fold 0's choice cannot change.
  std::vector<std::string> labels;
  for (const auto& e : d.episodes) labels.push_back(e.label);
  const auto fold = stratified_folds(labels, o.folds, o.seed);
  for (std::size_t i = 0; i < d.episodes.size(); ++i) {
    if (fold[i] != 0) continue;
    auto& fluents = d.episodes[i].fluents;
    for (std::size_t j = 0; j < fluents.size(); ++j) {
      fluents[j].prop = t.intern("spoiled" + std::to_string(i) + "-" + std::to_string(j));
    }
  }
  const auto spoiled = classify_cv(d, t, o);
  ASSERT_TRUE(spoiled.ok());
  for (std::size_t mi = 0; mi < 2; ++mi) {
    EXPECT_EQ(spoiled->methods[mi].tuned[0], tuned->methods[mi].tuned[0]) << mi;
  }
}

}  // namespace
}  // namespace verbd
