// The daemon serves what `verbd classify-cv` measures: each fold's training
// episodes are imported into the daemon (one verb per class and fold, in the
// experiment's training order), every held-out episode goes through
// POST /v1/classify, and its top verb must be the class the experiment
// predicted for it — for the signature and the k-NN, on generated data and,
// when present, on the authors' ww3d set.
#include <gtest/gtest.h>

#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/qual/lisp_reader.h"
#include "core/teach/classify_cv.h"
#include "core/teach/synthetic.h"
#include "shared_daemon.h"

namespace verbd::testing {
namespace {

class ClassifyParityTest : public SharedDaemonTest<ClassifyParityTest> {
 protected:
  static void SetUpTestSuite() { ASSERT_TRUE(start_daemon("classify-parity")); }

  // Runs the experiment, then the same folds through the daemon; verbs get
  // the prefix `tag` so that data sets do not meet.
  static void expect_parity(const Dataset& d, const SymbolTable& symbols, std::int32_t folds,
                            const std::string& tag) {
    CvOptions o;
    o.folds = folds;
    o.seed = 3;
    const auto report = classify_cv(d, symbols, o);
    ASSERT_TRUE(report.ok()) << report.error().describe();
    // The experiment's prediction for every episode: its truth unless listed as misclassified.
    // Kerr's ids are unique within a class: an episode is its class and id.
    std::map<std::string, std::map<std::string, std::string>> predicted;  // method -> class/id -> class
    for (const auto& m : report->methods) {
      for (const auto& e : d.episodes) predicted[m.method][e.label + "/" + e.id] = e.label;
      for (const auto& x : m.misclassified) predicted[m.method][x.truth + "/" + x.id] = x.predicted;
    }
    std::vector<std::string> labels;
    for (const auto& e : d.episodes) labels.push_back(e.label);
    const auto fold = stratified_folds(labels, folds, o.seed);
    const auto order = shuffled_by_class(labels, o.seed);
    auto c = daemon_->client();
    std::map<std::string, std::int32_t> disagreements;
    std::int32_t errors = 0;
    for (std::int32_t f = 0; f < folds; ++f) {
      const std::string prefix = tag + "-f" + std::to_string(f) + "-";
      std::vector<std::string> verbs;
      for (const auto& cls : report->classes) {
        verbs.push_back(prefix + cls);
        ASSERT_EQ(post(*c, "/v1/verbs", {{"name", prefix + cls}, {"roles", {"agent"}}}).status, 201);
        std::ostringstream lisp;
        for (std::size_t e : order) {
          if (fold[e] == f || d.episodes[e].label != cls) continue;
          lisp << "(" << d.episodes[e].id << "\n (\n";
          for (const auto& fl : d.episodes[e].fluents) {
            lisp << "(\"" << symbols.name(fl.prop) << "\" " << fl.start << " " << fl.end << ")\n";
          }
          lisp << " )\n)\n";
        }
        const auto imp = post_raw(*c, waiting("/v1/verbs/" + prefix + cls + ":import"), lisp.str(), "text/plain");
        ASSERT_EQ(imp.status, 201) << imp.body.dump();
      }
      for (std::size_t e = 0; e < d.episodes.size(); ++e) {
        if (fold[e] != f) continue;
        json fl = json::array();
        for (const auto& x : d.episodes[e].fluents) {
          fl.push_back({{"p", symbols.name(x.prop)}, {"start", x.start}, {"end", x.end}});
        }
        const json trace{{"fluents", fl}, {"length", d.episodes[e].length}};
        for (const std::string method : {"signature", "knn"}) {
          const auto r = post(*c, "/v1/classify", {{"trace", trace}, {"method", method}, {"verbs", verbs}});
          ASSERT_EQ(r.status, 200) << r.body.dump();
          const std::string top = r.body["ranking"][0]["verb"].get<std::string>().substr(prefix.size());
          if (top != predicted[method][d.episodes[e].label + "/" + d.episodes[e].id]) ++disagreements[method];
          if (top != d.episodes[e].label) ++errors;
        }
      }
    }
    EXPECT_EQ(disagreements["signature"], 0) << tag;
    EXPECT_EQ(disagreements["knn"], 0) << tag;
    EXPECT_GT(errors, 0) << tag << ": a set without errors would not show much";
  }
};

TEST_F(ClassifyParityTest, OnGeneratedOrderData) {
  SymbolTable t;
  OrderDatasetOptions g;
  g.classes = 4;
  g.per_class = 9;
  g.propositions = 4;
  g.noise = 16;
  const Dataset d = make_order_dataset(t, g);
  expect_parity(d, t, 3, "order");
}

TEST_F(ClassifyParityTest, OnTheAuthorsWw3d) {
  const std::string dir = std::string(VERBD_SHARED_DATA) + "/kerr/ww3d";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no ww3d data at " << dir;
  SymbolTable t;
  auto d = read_kerr_dir(dir, t);
  ASSERT_TRUE(d.ok()) << d.error().describe();
  expect_parity(*d, t, 3, "ww3d");
}

}  // namespace
}  // namespace verbd::testing
